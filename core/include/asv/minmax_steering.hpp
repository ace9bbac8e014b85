// The minmax steering law of the follow-the-leader gait (steering_law "minmax"; docs/reproduction.md
// "The laws"), after the thesis's chapter VI: "a different method for body steering which minimizes the
// maximum leg excursions".
//
// The driver still orders the steering point's velocity (speed and heading, as steering.c): the new head
// is where eqs. 3.1-3.3 put it. Of the body poses that keep the head there, the law takes the heading
// (and with it the body centre, HALFLENGTH behind the head) that minimises the largest leg excursion over
// the feet that count: the foothold of every leg in the air (for a middle or rear leg still in lift-off,
// the foothold it will step into), where each will stand next. (Counting the supporting feet too made the
// law worse than the centroid law: a foot near the end of its stroke is far out of its volume's centre
// whatever the heading, and the heading then chases it; docs/reproduction.md "The laws".) A foot's excursion is its
// distance from its working volume's centre, x and y, as a share of the volume's half-width along that axis (1: on a
// face), the larger of the two. The heading is searched within yaw_window of the centroid law's
// (eq. 3.4), with a small preference for it where the objective is flat, and its offset from the centroid
// law's changes by at most offset_rate (a greedy choice tick by tick, with the rate filters' lag, otherwise
// swings from one worst foot to the next); eqs. 3.5-3.13 then give the ordered rates, as in steering.c.
// The front legs keep the listing's footholds (ft_traj.c).
#pragma once

#include "asv/steering.hpp"
#include "asv/types.hpp"
#include "asv/working_volume.hpp"

namespace asv {

struct MinmaxConfig {
  double yaw_window = 0.1;    // the heading is searched within this of the centroid law's [rad]
  double offset_rate = 0.05;  // ... and its offset from it changes by at most this [rad/s]
  double tie_weight = 1e-3;   // excursion per rad of heading away from the centroid law's: breaks flat ties
  int scan = 13;              // coarse samples of the window, before the golden-section refinement
  int refine = 24;            // golden-section steps
};

// A foot's excursion from its volume's centre (x and y, each as a share of the half-width; the larger).
double excursion_share(const WorkingVolume& v, const Vec3& foot_body);

struct MinmaxSteeringResult {
  SteeringResult steering;   // as steering.c's, with the minmax heading as desired_yaw
  double centroid_yaw = 0;   // the centroid law's desired yaw (eq. 3.4) [rad]
  double objective = 0;      // the largest excursion at the chosen pose (share of the half-width)
  double max_excursion = 0;  // the distance of that foot from its volume centre, x and y [m]
  int worst_leg = 0;         // the leg of that foot (0: no foot counted)
  double offset = 0;         // the chosen heading minus the centroid law's [rad] (the next tick's previous_offset)
};

// points: each leg's point in the earth frame (see above); counts: whether it counts; previous_offset: the
// offset of the last tick (0 at the start).
MinmaxSteeringResult minmax_steering(const Pose& pose, double speed, double heading, const PerLeg<Vec3>& footholds,
                                     const PerLeg<Vec3>& points, const PerLeg<bool>& counts,
                                     const PerLeg<WorkingVolume>& cwv, double dt, double previous_offset = 0.0,
                                     const MinmaxConfig& cfg = {});

}  // namespace asv
