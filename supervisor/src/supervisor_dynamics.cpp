// The supervisor's dynamics estimate (docs/dynamics.md "Forces and the ZMP in the controller"): with --dynamics
// (scenario key "dynamics": true), each tick's commanded motion goes through the core's DynamicsModel and the result
// is published on DYNAMICS, before BODY_STATE of the same tick. An observer: nothing of it feeds back into walking.
#include <cmath>

#include "asv/dynamics.hpp"
#include "asv/dynamics_t.hpp"
#include "asv/supervisor_node.hpp"

namespace asv {

struct SupervisorDynamics {
  DynamicsModel model;
};

void SupervisorNode::publish_dynamics(const body_state_t& b) {
  if (!dynamics_) dynamics_ = std::make_shared<SupervisorDynamics>();
  const SupervisorTick& tk = last_;
  DynamicsInput in;
  in.dt = opt_.walk.dt;
  in.reset = tk.reset;
  in.pose = tk.pose;
  in.rates = tk.rates;
  const int faulty = det_.faulty_mask();
  for (int leg = 1; leg <= kNumLegs; ++leg) {
    const FootState& s = sup_.leg(leg).state;
    in.foot_earth[leg - 1] = s.foot_earth;
    // a faulty leg does not count as support (as for the stability margin)
    in.support[leg - 1] = s.sub == SubPhase::Support && !(faulty & (1 << (leg - 1)));
  }
  const DynamicsEstimate& e = dynamics_->model.step(in);
  dynamics_t d{};
  d.utime = b.utime, d.tick = b.tick, d.t = b.t;
  d.support_mask = static_cast<int8_t>(e.support_mask);
  for (int k = 0; k < 3; ++k) d.ground_force[k] = e.ground_force[k];
  d.cg[0] = e.cg.x(), d.cg[1] = e.cg.y();
  d.zmp[0] = e.ground.zmp.x(), d.zmp[1] = e.ground.zmp.y();
  d.zmp_margin = e.ground.zmp_margin;
  d.feasible = e.ground.feasible;
  d.pulling_mask = static_cast<int8_t>(e.ground.pulling_mask);
  d.max_friction = e.ground.max_friction;
  for (int i = 0; i < kNumLegs; ++i) {
    const LegDynamics& l = e.legs[i];
    d.friction[i] = e.ground.friction[i];
    for (int k = 0; k < 3; ++k) {
      d.foot_force[i][k] = e.ground.force[i][k];
      d.actuator_force[i][k] = l.actuator[k];
      d.actuator_power[i][k] = l.power[k];
      d.joint_accel[i][k] = l.qdd_analytic[k];
      d.joint_accel_raw[i][k] = l.qdd_raw[k];
      d.joint_accel_filtered[i][k] = l.qdd_filtered[k];
    }
  }
  d.power_signed = e.power_signed, d.power_positive = e.power_positive, d.power_absolute = e.power_absolute;
  for (int k = 0; k < 3; ++k) d.body_accel[k] = e.body_accel[k], d.body_accel[3 + k] = e.body_ang_accel[k];
  publish(lcm_, "DYNAMICS", d);
}

}  // namespace asv
