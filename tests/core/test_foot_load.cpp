// Static foot loads and actuator loads (core/foot_load.hpp): worked cases by hand, the Jacobian
// against finite differences of the forward kinematics, and virtual work against a direct balance.
#include <gtest/gtest.h>

#include "asv/foot_load.hpp"
#include "asv/foot_trajectory.hpp"

namespace asv {
namespace {

constexpr double kW = thesis::kVehicleMass * thesis::kGravity;  // 26,478 N

PerLeg<Vec3> feet(std::initializer_list<Vec3> list) {
  PerLeg<Vec3> f{};
  int i = 0;
  for (const auto& v : list) f[i++] = v;
  return f;
}

TEST(FootLoad, ThreeFeetOfATripodCarryTheirDeterminateShares) {
  // feet at (1, 1), (1, -1), (-1, 0); centre of mass at the origin:
  // moment about y: f1 + f2 - f3 = 0; about x: f1 - f2 = 0; sum = W -> f3 = W/2, f1 = f2 = W/4
  const auto p = feet({{1, 1, 0}, {1, -1, 0}, {-1, 0, 0}, {5, 5, 0}, {5, -5, 0}, {-5, 0, 0}});
  const PerLeg<bool> s{true, true, true, false, false, false};
  const VerticalLoads l = vertical_foot_loads(p, s, Vec3::Zero(), kW);
  EXPECT_TRUE(l.balanced);
  EXPECT_EQ(l.supporting, 3);
  EXPECT_NEAR(l.normal[0], kW / 4, 1e-9);
  EXPECT_NEAR(l.normal[1], kW / 4, 1e-9);
  EXPECT_NEAR(l.normal[2], kW / 2, 1e-9);
  EXPECT_EQ(l.normal[3], 0.0);
}

TEST(FootLoad, SixSymmetricFeetShareEquallyByTheLeastNormRule) {
  const auto p = feet({{1.5, 1, 0}, {1.5, -1, 0}, {0, 1, 0}, {0, -1, 0}, {-1.5, 1, 0}, {-1.5, -1, 0}});
  const PerLeg<bool> all{true, true, true, true, true, true};
  const VerticalLoads l = vertical_foot_loads(p, all, Vec3::Zero(), kW);
  EXPECT_TRUE(l.balanced);
  for (double f : l.normal) EXPECT_NEAR(f, kW / 6, 1e-9);
}

TEST(FootLoad, FourFeetBalanceAnOffsetCentreAndMinimiseTheSquares) {
  // a rectangle +-1 x +-1, centre of mass at (0.2, 0): force and moments hold; of all solutions
  // f = (W/4 + 0.1 W/2... ) the least-norm one is symmetric in y: f_front = W/4 + W/20, f_rear = W/4 - W/20
  const auto p = feet({{1, 1, 0}, {1, -1, 0}, {-1, 1, 0}, {-1, -1, 0}});
  const PerLeg<bool> s{true, true, true, true, false, false};
  const VerticalLoads l = vertical_foot_loads(p, s, Vec3(0.2, 0, 0), kW);
  EXPECT_TRUE(l.balanced);
  EXPECT_NEAR(l.normal[0], kW * 0.3, 1e-9);
  EXPECT_NEAR(l.normal[1], kW * 0.3, 1e-9);
  EXPECT_NEAR(l.normal[2], kW * 0.2, 1e-9);
  EXPECT_NEAR(l.normal[3], kW * 0.2, 1e-9);
}

TEST(FootLoad, OutsideTheSupportAFootWouldHaveToPullAndTwoFeetCannotBalance) {
  const auto p = feet({{1, 1, 0}, {1, -1, 0}, {-1, 0, 0}});
  const PerLeg<bool> s{true, true, true, false, false, false};
  const VerticalLoads out = vertical_foot_loads(p, s, Vec3(-2, 0, 0), kW);
  EXPECT_TRUE(out.balanced);
  EXPECT_LT(out.normal[0], 0.0);  // f1 + f2 = (1 - 3)/2 W < 0
  const PerLeg<bool> two{true, true, false, false, false, false};
  const VerticalLoads l2 = vertical_foot_loads(p, two, Vec3::Zero(), kW);
  EXPECT_FALSE(l2.balanced);
  EXPECT_NEAR(l2.normal[0] + l2.normal[1], kW, 1e-6 * kW);  // the force balance still holds
}

TEST(FootLoad, JacobianMatchesFiniteDifferencesOfTheForwardKinematics) {
  for (int leg = 1; leg <= kNumLegs; ++leg) {
    const JointValues q = inverse_kinematics(leg, initial_foot_state(leg).foot_body);
    const Mat3 j = foot_jacobian(leg, q);
    const double e = 1e-6;
    for (int k = 0; k < 3; ++k) {
      JointValues lo = q, hi = q;
      double* plo = k == 0 ? &lo.d1 : k == 1 ? &lo.d2 : &lo.theta;
      double* phi = k == 0 ? &hi.d1 : k == 1 ? &hi.d2 : &hi.theta;
      *plo -= e, *phi += e;
      const Vec3 fd = (forward_kinematics(leg, hi) - forward_kinematics(leg, lo)) / (2 * e);
      for (int r = 0; r < 3; ++r) EXPECT_NEAR(j(r, k), fd(r), 1e-6) << "leg " << leg << " row " << r << " col " << k;
    }
  }
}

TEST(FootLoad, VirtualWorkGivesTheActuatorLoadsOfAVerticalReaction) {
  // an upward reaction f on the foot: d2 (horizontal) carries nothing, d1 carries f * 4 cos(theta)
  // (the pantograph's 4:1 vertical lever) against it, and the hip torque is the moment of f about
  // the hip axis (x) through the foot's lateral offset y_foot - y_hip
  for (int leg = 1; leg <= kNumLegs; ++leg) {
    const JointValues q = inverse_kinematics(leg, initial_foot_state(leg).foot_body);
    const double f = kW / 3;
    const ActuatorLoads a = actuator_loads(leg, q, Vec3(0, 0, f));
    EXPECT_NEAR(a.f_d2, 0.0, 1e-9);
    EXPECT_NEAR(a.f_d1, 4.0 * std::cos(q.theta) * f, 1e-6);
    const Vec3 foot = forward_kinematics(leg, q);
    EXPECT_NEAR(a.tau_theta, -(foot.y() - hip_position(leg).y()) * f, 1e-6);
  }
}

}  // namespace
}  // namespace asv
