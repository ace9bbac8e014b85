#include "asv/vehicle_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "asv/body_motion.hpp"
#include "asv/foot_trajectory.hpp"

namespace asv {

JointValues initial_joints(int leg) {
  // the feet on init.c's footholds under the init pose (init.c's own b_footpos is the volume
  // centre, inconsistent with its footpos; one tick later the legs use invh * footpos too)
  const Mat4 invh = inverse_transform(homogeneous_transform(Pose{}));
  return inverse_kinematics(leg, transform_point(invh, initial_foot_state(leg).foot_earth));
}

bool looks_like_reset(const Pose& previous, const Pose& now, double min_jump) {
  const Pose init{};
  const bool at_init = (now.position - init.position).norm() < 1e-9 && std::abs(now.roll) < 1e-12 &&
                       std::abs(now.pitch) < 1e-12 && std::abs(now.yaw) < 1e-12;
  return at_init && (previous.position - now.position).norm() > min_jump;
}

VehicleModel::VehicleModel(VehicleConfig config) : config_(config) { reset(); }

void VehicleModel::reset() {
  for (int leg = 1; leg <= kNumLegs; ++leg) joints_[leg - 1] = initial_joints(leg);
  contact_.fill(false);
  touchdown_.fill(Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
  steps_ = 0;
}

namespace {
bool finite(const JointValues& q) { return std::isfinite(q.d1) && std::isfinite(q.d2) && std::isfinite(q.theta); }
}  // namespace

VehicleSnapshot VehicleModel::step(const Pose& body, const PerLeg<std::optional<JointValues>>& commanded, bool reset) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (reset) {
    contact_.fill(false);
    touchdown_.fill(Vec3::Constant(nan));
  }
  const Mat4 h = homogeneous_transform(body);
  VehicleSnapshot s;
  for (int i = 0; i < kNumLegs; ++i) {
    // the actuators follow a live controller's setpoint; a silent one's hold (hydraulic lock)
    const bool alive = commanded[i].has_value() && finite(*commanded[i]);
    if (alive) joints_[i] = *commanded[i];
    s.alive[i] = alive;
    s.joints[i] = joints_[i];
    s.foot_body[i] = forward_kinematics(i + 1, joints_[i]);
    const Vec3 foot = transform_point(h, s.foot_body[i]);
    s.foot_earth[i] = foot;
    // sticky contact: from the tick the foot reaches the ground until the leg lifts it off
    const double ground = ground_under(config_.terrain, config_.ground_z, foot.x(), foot.y());
    s.ground[i] = ground;
    s.clearance[i] = foot.z() - ground;
    const bool on_ground = foot.z() <= ground + config_.contact_tolerance;
    if (on_ground && !contact_[i]) touchdown_[i] = foot;
    if (!on_ground) touchdown_[i] = Vec3::Constant(nan);
    contact_[i] = on_ground;
    s.contact[i] = on_ground;
    s.touchdown[i] = touchdown_[i];
    // slip is motion along the ground: a foot settling or unloading inside the contact band
    // moves vertically by up to contact_tolerance without slipping
    s.slip[i] = on_ground ? (foot - touchdown_[i]).head<2>().norm() : 0.0;
    s.max_slip = std::max(s.max_slip, s.slip[i]);
  }
  ++steps_;
  return s;
}

}  // namespace asv
