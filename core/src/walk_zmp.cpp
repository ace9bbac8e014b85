// The walk cycle's hook for the ZMP-aware deceleration and stability check (asv/zmp_limit.hpp; docs/dynamics.md
// "A ZMP-aware deceleration"): after decelerate.c, the tick's rates go through zmp_limit() with the support the
// supervisor knows (the legs' last reports, as for the static margin) and the body's pose after the tick.
#include <algorithm>

#include "asv/walk_cycle.hpp"

namespace asv {

BodyRates WalkSupervisor::zmp_limit_tick(const BodyMotionStep& body, const SupportPlane& plane, const Deceleration& dec,
                                         ZmpLimitResult& out) const {
  ZmpLimitInput in;
  in.dt = config_.dt;
  in.cg = body.pose.position.head<2>();  // the model's centre of mass lies on the body's z axis (docs/dynamics.md)
  // h: the body centre's height above the support plane plus the model's centre of mass below it (> 0 by a floor
  // of 1 cm, so that a body put on the ground still gives a finite limit)
  in.cg_height = std::max(0.01, plane.height_of(body.pose.position) + model_cg_offset_z());
  for (const LegReport& l : legs_)
    if (l.state.sub == SubPhase::Support) in.feet.emplace_back(l.state.foot_earth.x(), l.state.foot_earth.y());
  in.prev_earth_velocity = homogeneous_transform(pose_).topLeftCorner<3, 3>() * rates_.trans;  // pose_: before
  in.rotation = body.h.topLeftCorner<3, 3>();
  in.rates = dec.rates;
  in.slowed = dec.slowed;
  out = zmp_limit(config_.zmp, in);
  return out.rates;
}

}  // namespace asv
