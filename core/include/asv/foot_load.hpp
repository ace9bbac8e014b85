// Static foot loads: the share of the vehicle's weight that each supporting foot carries, and the
// actuator loads (F_d1, F_d2, hip torque) that hold it, by virtual work through the pantograph
// (docs/legbus.md "The load frame"). Quasi-static: no accelerations, no friction forces; the
// centre of mass is an argument (the body origin unless a model says otherwise).
#pragma once

#include "asv/leg_kinematics.hpp"
#include "asv/types.hpp"

namespace asv {

struct VerticalLoads {
  PerLeg<double> normal{};  // vertical ground reaction on each foot [N], + up; 0 for a foot in the air
  int supporting = 0;       // feet that carry load
  // the force and both moment balances hold (to 1e-9 of the weight): false with fewer than three
  // feet, feet in a line, or a centre of mass the least-norm solution cannot balance
  bool balanced = false;
};

// Distributes `weight` [N] acting at `com` (earth frame; only x, y matter) over the supporting feet
// (earth frame): sum f_i = W, sum f_i (x_i - x_c) = 0, sum f_i (y_i - y_c) = 0. Three feet not in a
// line: the unique solution; four or more: the least-norm one (min sum f_i^2, the rule of the load
// frame); fewer, or feet in a line: the force balance exactly and the moments by least squares
// (least norm among those; `balanced` false). A
// centre of mass outside the support polygon gives a negative share (a foot that would have to pull).
VerticalLoads vertical_foot_loads(const PerLeg<Vec3>& feet_earth, const PerLeg<bool>& supporting, const Vec3& com,
                                  double weight);

// d foot_body / d(d1, d2, theta) at q: column j is the foot's velocity per unit rate of joint j
// (eqs. 3.40-3.42 differentiated; the map is linear in d1, d2 and a rotation in theta).
Mat3 foot_jacobian(int leg, const JointValues& q);

struct ActuatorLoads {
  double f_d1 = 0.0;       // force of the vertical actuator along d1 [N]
  double f_d2 = 0.0;       // force of the horizontal actuator along d2 [N]
  double tau_theta = 0.0;  // hip roll torque [N m]
};

// The actuator loads that hold a ground reaction `force_body` [N] (body frame) at the foot in
// static equilibrium: by virtual work, tau = -J(q)^T f (the actuators push against the ground's push).
ActuatorLoads actuator_loads(int leg, const JointValues& q, const Vec3& force_body);

}  // namespace asv
