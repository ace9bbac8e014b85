// Foothold selection (thesis III.C.3; ft_traj.c transfer_trajectory):
//  - wave gait: the touchdown point on the line through the volume centre along the predicted
//    velocity of that body point, 0.9 of the way to the volume's boundary (recomputed every tick);
//  - follow-the-leader: the front legs project a new foothold along the steering point's velocity;
//    the middle and rear legs step into the foothold abandoned by the leg two numbers ahead.
#pragma once

#include "asv/types.hpp"
#include "asv/working_volume.hpp"

namespace asv {

// Wave-gait touchdown point in the body frame (docs/conventions.md: velocity v + w x r of the volume centre).
Vec3 wave_touchdown_body(const WorkingVolume& cwv, const BodyRates& rates);

// FTL new foothold of a front leg (1 or 2) in the body frame: the point proj_dist = 0.21666 L ahead
// of the steering point along its velocity, carried perpendicular to that velocity onto the
// foothold line y = +-0.82 m (listing L3175-L3195).
Vec3 ftl_front_foothold_body(int leg, const BodyRates& rates);

// Heading of the steering point's velocity relative to body x (atan2(vy + wz HALFLENGTH, vx)).
double steering_point_heading(const BodyRates& rates);

}  // namespace asv
