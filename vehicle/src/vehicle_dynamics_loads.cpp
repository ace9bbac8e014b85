// The leg bus's load frames from the supervisor's dynamics estimate (docs/dynamics.md "Forces and the ZMP in the
// controller", docs/legbus.md "The load frame"): with --dynamics each board sends the actuator loads of DYNAMICS of the
// tick (the commanded motion's, on the model's masses) instead of the static share of the weight.
#include "asv/vehicle_node.hpp"

namespace asv {

bool VehicleNode::apply_dynamics_loads(int64_t tick) {
  if (!dynamics_ || dynamics_->tick != tick) return false;  // none for this tick: the static estimate
  for (int i = 0; i < kNumLegs; ++i) {
    if (!boards_[i]) continue;
    legbus::Load l;
    l.f_d1 = dynamics_->actuator_force[i][0];
    l.f_d2 = dynamics_->actuator_force[i][1];
    l.torque_theta = dynamics_->actuator_force[i][2];
    boards_[i]->board.set_load(l);
  }
  return true;
}

}  // namespace asv
