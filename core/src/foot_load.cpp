#include "asv/foot_load.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "asv/constants.hpp"

namespace asv {

VerticalLoads vertical_foot_loads(const PerLeg<Vec3>& feet_earth, const PerLeg<bool>& supporting, const Vec3& com,
                                  double weight) {
  VerticalLoads out;
  int idx[kNumLegs];
  for (int i = 0; i < kNumLegs; ++i)
    if (supporting[i]) idx[out.supporting++] = i;
  const int n = out.supporting;
  if (n == 0) return out;
  // rows: force balance, moment about the centre of mass around y (x lever) and around x (y lever).
  // Where not all three can hold, the force balance comes first: its row weighs 1e6 against the
  // moments (lever arms of metres), so an unbalanced support still carries the whole weight.
  constexpr double kForceRowWeight = 1e6;
  Eigen::MatrixXd a(3, n);
  for (int j = 0; j < n; ++j) {
    const Vec3& p = feet_earth[idx[j]];
    a(0, j) = kForceRowWeight;
    a(1, j) = p.x() - com.x();
    a(2, j) = p.y() - com.y();
  }
  const Eigen::Vector3d b(kForceRowWeight * weight, 0.0, 0.0);
  const Eigen::VectorXd f = a.completeOrthogonalDecomposition().solve(b);  // least norm
  for (int j = 0; j < n; ++j) out.normal[idx[j]] = f(j);
  const Eigen::Vector3d r = a * f - b;
  out.balanced = n >= 3 && std::abs(r(0)) / kForceRowWeight <= 1e-9 * std::max(1.0, std::abs(weight)) &&
                 r.tail<2>().norm() <= 1e-9 * std::max(1.0, std::abs(weight));
  return out;
}

Mat3 foot_jacobian(int leg, const JointValues& q) {
  // eqs. 3.40-3.42 (leg_kinematics.cpp forward_kinematics): x = hx +- R d2, a = R L3 + 4 d1,
  // y = hy + a sin(th) + l4 cos(th), z = hz + l4 sin(th) - a cos(th); l4 from the hip offset
  const Vec3 at = forward_kinematics(leg, q);
  const Vec3 h = hip_position(leg);
  const double s = std::sin(q.theta), c = std::cos(q.theta);
  const double dy = at.y() - h.y(), dz = at.z() - h.z();  // (a s + l4 c, l4 s - a c)
  const double da_dd1 = 4.0;                              // a = 5 L3 + 4 d1 (docs/leg_kinematics.md)
  const double dx_dd2 = leg >= 5 ? -thesis::kPantographRatio : thesis::kPantographRatio;  // rear legs mirrored
  Mat3 j = Mat3::Zero();
  j(1, 0) = da_dd1 * s;
  j(2, 0) = -da_dd1 * c;
  j(0, 1) = dx_dd2;
  j(1, 2) = -dz;  // d/dth (a s + l4 c) = a c - l4 s = -(l4 s - a c)
  j(2, 2) = dy;   // d/dth (l4 s - a c) = l4 c + a s
  return j;
}

ActuatorLoads actuator_loads(int leg, const JointValues& q, const Vec3& force_body) {
  const Vec3 tau = -foot_jacobian(leg, q).transpose() * force_body;
  return {tau.x(), tau.y(), tau.z()};
}

}  // namespace asv
