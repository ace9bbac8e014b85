// A restarted supervisor's WalkSupervisor (docs/fault_tolerance.md "Supervisor restart"): the
// state walk.c's main loop carries from one tick to the next, taken from a snapshot instead of
// init.c. Pure: the supervisor node converts the messages (supervisor_rebuild.cpp).
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "asv/leg_phase.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {

namespace {
bool finite3(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }
}  // namespace

void WalkSupervisor::restore(const WalkSnapshot& s) {
  if (s.tick < 0) throw std::invalid_argument("snapshot tick " + std::to_string(s.tick) + " is negative");
  if (!finite3(s.pose.position) || !std::isfinite(s.pose.roll) || !std::isfinite(s.pose.pitch) ||
      !std::isfinite(s.pose.yaw))
    throw std::invalid_argument("snapshot pose is not finite");
  if (std::isnan(s.period) || s.period == 0.0) throw std::invalid_argument("snapshot period is NaN or 0");
  if (!std::isfinite(s.body_phase) || s.body_phase < 0.0 || s.body_phase >= 1.0)
    throw std::invalid_argument("snapshot body phase is outside [0, 1)");
  for (int i = 0; i < kNumLegs; ++i) {
    if (!std::isfinite(s.phase[i]) || s.phase[i] < 0.0 || s.phase[i] >= 1.0)
      throw std::invalid_argument("snapshot phase of leg " + std::to_string(i + 1) + " is outside [0, 1)");
    const FootState& f = s.legs[i].state;
    if (!finite3(f.foot_earth) || !finite3(f.foot_body) || !finite3(f.foothold) || !finite3(f.old_foothold))
      throw std::invalid_argument("snapshot state of leg " + std::to_string(i + 1) + " is not finite");
  }
  gait_ = s.gait;
  tick_ = s.tick;
  pose_ = s.pose;
  rates_ = BodyRates{};  // every leg held while no supervisor ran: the body stands
  body_phase_ = s.body_phase;
  direction_ = s.direction;
  period_ = s.period;
  phase_ = s.phase;
  legs_ = s.legs;
  containment_ = false;
  air_leg_ = 0;
  air_sub_ = SubPhase::Support;
  resume_leg_ = 1;
  locked_.fill(false);
}

Pose pose_from_h(const Mat4& h) {
  // H = T * Rz(yaw) * Ry(pitch) * Rx(roll) (eq. 3.20, docs/conventions.md)
  Pose p;
  p.position = h.block<3, 1>(0, 3);
  p.yaw = std::atan2(h(1, 0), h(0, 0));
  p.pitch = std::asin(std::max(-1.0, std::min(1.0, -h(2, 0))));
  p.roll = std::atan2(h(2, 1), h(2, 2));
  return p;
}

}  // namespace asv
