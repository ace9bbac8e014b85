// Tests for body_motion.{hpp,cpp} (body_rates.c; thesis eqs. 3.14-3.39, docs/conventions.md "Body rates"):
// the homogeneous transform of eq. 3.20, its rigid inverse, transform_point, the Euler-rate
// transform of eq. 3.38 and one tick of body_motion_step (regulators, rate filters, integration).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "asv/body_motion.hpp"

namespace asv {
namespace {

constexpr double kPi = 3.14159265358979323846;

// eq. 3.20 written out element by element (Psi = yaw, Phi = pitch, Theta = roll):
//   [ cPsi cPhi   cPsi sPhi sTh - sPsi cTh   cPsi sPhi cTh + sPsi sTh   x ]
//   [ sPsi cPhi   sPsi sPhi sTh + cPsi cTh   sPsi sPhi cTh - cPsi sTh   y ]
//   [ -sPhi       cPhi sTh                   cPhi cTh                   z ]
//   [ 0           0                          0                          1 ]
Mat4 eq_3_20(double roll, double pitch, double yaw, const Vec3& t) {
  const double cps = std::cos(yaw), sps = std::sin(yaw);
  const double cph = std::cos(pitch), sph = std::sin(pitch);
  const double cth = std::cos(roll), sth = std::sin(roll);
  Mat4 m;
  m(0, 0) = cps * cph;
  m(0, 1) = cps * sph * sth - sps * cth;
  m(0, 2) = cps * sph * cth + sps * sth;
  m(0, 3) = t.x();
  m(1, 0) = sps * cph;
  m(1, 1) = sps * sph * sth + cps * cth;
  m(1, 2) = sps * sph * cth - cps * sth;
  m(1, 3) = t.y();
  m(2, 0) = -sph;
  m(2, 1) = cph * sth;
  m(2, 2) = cph * cth;
  m(2, 3) = t.z();
  m(3, 0) = 0.0;
  m(3, 1) = 0.0;
  m(3, 2) = 0.0;
  m(3, 3) = 1.0;
  return m;
}

// Rz(yaw) Ry(pitch) Rx(roll) built independently with Eigen's angle-axis rotations
Eigen::Matrix3d rot_zyx(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Pose make_pose(double x, double y, double z, double roll, double pitch, double yaw) {
  Pose p;
  p.position = Vec3(x, y, z);
  p.roll = roll;
  p.pitch = pitch;
  p.yaw = yaw;
  return p;
}

TEST(BodyMotion, HomogeneousTransformMatchesEq320ElementByElement) {
  std::mt19937 rng(20240517u);
  std::uniform_real_distribution<double> ang(-kPi, kPi);
  std::uniform_real_distribution<double> pitch_d(-1.4, 1.4);
  std::uniform_real_distribution<double> pos(-10.0, 10.0);
  for (int n = 0; n < 100; ++n) {
    const double roll = ang(rng), pitch = pitch_d(rng), yaw = ang(rng);
    const Vec3 t(pos(rng), pos(rng), pos(rng));
    const Mat4 h = homogeneous_transform(make_pose(t.x(), t.y(), t.z(), roll, pitch, yaw));
    const Mat4 e = eq_3_20(roll, pitch, yaw, t);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) EXPECT_NEAR(h(i, j), e(i, j), 1e-14) << "case " << n << " element " << i << j;
    // the rotation part is Rz(yaw) Ry(pitch) Rx(roll) (independent construction)
    EXPECT_LT((h.topLeftCorner<3, 3>() - rot_zyx(roll, pitch, yaw)).cwiseAbs().maxCoeff(), 1e-14) << n;
    // bottom row exactly (0 0 0 1)
    EXPECT_EQ(h(3, 0), 0.0);
    EXPECT_EQ(h(3, 1), 0.0);
    EXPECT_EQ(h(3, 2), 0.0);
    EXPECT_EQ(h(3, 3), 1.0);
  }
}

TEST(BodyMotion, IdentityAtZeroPose) {
  const Mat4 h = homogeneous_transform(make_pose(0, 0, 0, 0, 0, 0));
  EXPECT_EQ(h, Mat4::Identity());
  // default pose: level at H0 = 1.60 m
  const Mat4 h0 = homogeneous_transform(Pose{});
  Mat4 expect = Mat4::Identity();
  expect(2, 3) = 1.60;
  EXPECT_LT((h0 - expect).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(BodyMotion, InverseTransformIsInverse) {
  std::mt19937 rng(7u);
  std::uniform_real_distribution<double> ang(-kPi, kPi);
  std::uniform_real_distribution<double> pos(-10.0, 10.0);
  for (int n = 0; n < 100; ++n) {
    const Mat4 h = homogeneous_transform(make_pose(pos(rng), pos(rng), pos(rng), ang(rng), ang(rng) * 0.45, ang(rng)));
    const Mat4 inv = inverse_transform(h);
    EXPECT_LT((h * inv - Mat4::Identity()).cwiseAbs().maxCoeff(), 1e-12) << n;
    EXPECT_LT((inv * h - Mat4::Identity()).cwiseAbs().maxCoeff(), 1e-12) << n;
    // translation part -R^T t (docs/conventions.md: invh[i][3] = -sum_j h[j][i] h[j][3])
    const Eigen::Matrix3d r = h.topLeftCorner<3, 3>();
    const Vec3 t = h.topRightCorner<3, 1>();
    EXPECT_LT((inv.topRightCorner<3, 1>() - (-r.transpose() * t)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((inv - h.inverse()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(BodyMotion, TransformPoint) {
  // yaw 90 deg, translation (1, 2, 3): body x axis -> earth y; point (1, 0, 0) -> (1, 3, 3)
  const Mat4 h = homogeneous_transform(make_pose(1.0, 2.0, 3.0, 0.0, 0.0, kPi / 2.0));
  const Vec3 p = transform_point(h, Vec3(1.0, 0.0, 0.0));
  EXPECT_NEAR(p.x(), 1.0, 1e-15);
  EXPECT_NEAR(p.y(), 3.0, 1e-15);
  EXPECT_NEAR(p.z(), 3.0, 1e-15);
  // body y (0, 1, 0) -> earth -x: (0, 2, 3)
  const Vec3 q = transform_point(h, Vec3(0.0, 1.0, 0.0));
  EXPECT_NEAR(q.x(), 0.0, 1e-15);
  EXPECT_NEAR(q.y(), 2.0, 1e-15);
  EXPECT_NEAR(q.z(), 3.0, 1e-15);
  // body at (0, 0, 1.6) level: a foot at body z -1.6 is on the ground, earth z 0
  const Vec3 f = transform_point(homogeneous_transform(Pose{}), Vec3(1.55, 0.95, -1.60));
  EXPECT_NEAR(f.x(), 1.55, 1e-15);
  EXPECT_NEAR(f.y(), 0.95, 1e-15);
  EXPECT_NEAR(f.z(), 0.0, 1e-15);
  // random: transform_point == (H [p;1]).head(3); round trip with the inverse
  std::mt19937 rng(11u);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int n = 0; n < 50; ++n) {
    const Mat4 m = homogeneous_transform(make_pose(u(rng), u(rng), u(rng), u(rng), u(rng) / 3.0, u(rng)));
    const Vec3 a(u(rng), u(rng), u(rng));
    const Vec3 b = transform_point(m, a);
    EXPECT_LT((b - (m * a.homogeneous()).head<3>()).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((transform_point(inverse_transform(m), b) - a).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(BodyMotion, EulerRatesEq338) {
  // identity at zero attitude: (roll', pitch', yaw') = (wx, wy, wz)
  const Vec3 w(0.3, -0.2, 0.7);
  const Vec3 e0 = euler_rates(0.0, 0.0, w);
  EXPECT_EQ(e0.x(), 0.3);
  EXPECT_EQ(e0.y(), -0.2);
  EXPECT_EQ(e0.z(), 0.7);

  std::mt19937 rng(338u);
  std::uniform_real_distribution<double> ang(-kPi, kPi);
  std::uniform_real_distribution<double> pitch_d(-1.3, 1.3);
  std::uniform_real_distribution<double> rate(-2.0, 2.0);
  for (int n = 0; n < 100; ++n) {
    const double roll = ang(rng), pitch = pitch_d(rng), yaw = ang(rng);
    const Vec3 om(rate(rng), rate(rng), rate(rng));
    const Vec3 e = euler_rates(roll, pitch, om);
    // eq. 3.38 as docs/conventions.md writes it
    const double s = std::sin(roll) * om.y() + std::cos(roll) * om.z();
    EXPECT_NEAR(e.x(), om.x() + std::tan(pitch) * s, 1e-12) << n;
    EXPECT_NEAR(e.y(), std::cos(roll) * om.y() - std::sin(roll) * om.z(), 1e-12) << n;
    EXPECT_NEAR(e.z(), s / std::cos(pitch), 1e-12) << n;
    // Independent check: with R = Rz Ry Rx, the body angular velocity is skew^-1(R^T dR/dt).
    // Central difference of R along the Euler rates, step 1e-6: error O(1e-12) * rates.
    const double hstep = 1e-6;
    const Eigen::Matrix3d rp = rot_zyx(roll + hstep * e.x(), pitch + hstep * e.y(), yaw + hstep * e.z());
    const Eigen::Matrix3d rm = rot_zyx(roll - hstep * e.x(), pitch - hstep * e.y(), yaw - hstep * e.z());
    const Eigen::Matrix3d rdot = (rp - rm) / (2.0 * hstep);
    const Eigen::Matrix3d sk = rot_zyx(roll, pitch, yaw).transpose() * rdot;
    const Vec3 w_back(sk(2, 1), sk(0, 2), sk(1, 0));
    EXPECT_LT((w_back - om).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + e.cwiseAbs().maxCoeff())) << n;
  }
}

BodyMotionStep tick(const Pose& p, const BodyRates& cur, const OrderedRates& ord, double dt = 0.01) {
  return body_motion_step(p, cur, ord, SupportPlane{}, BodyMotionParams{}, dt);
}

TEST(BodyMotionStep, LevelAtRestStaysExactlyAtRest) {
  Pose p;  // (0, 0, H0), level
  BodyRates r;
  for (int k = 0; k < 500; ++k) {
    const BodyMotionStep s = tick(p, r, OrderedRates{});
    p = s.pose;
    r = s.rates;
  }
  EXPECT_EQ(p.position.x(), 0.0);
  EXPECT_EQ(p.position.y(), 0.0);
  EXPECT_EQ(p.position.z(), 1.60);
  EXPECT_EQ(p.roll, 0.0);
  EXPECT_EQ(p.pitch, 0.0);
  EXPECT_EQ(p.yaw, 0.0);
  EXPECT_EQ(r.trans, Vec3::Zero());
  EXPECT_EQ(r.rot, Vec3::Zero());
}

TEST(BodyMotionStep, LongitudinalStepFirstOrderTau2) {
  // vx step 0.5 m/s, tau2 = 0.25 s, dt = 0.01: after one tick vx = 0.01 * 0.5 / 0.25 = 0.02 m/s;
  // after n ticks vx = 0.5 (1 - (1 - 0.04)^n)  (eq. 3.35 recursion, new = dt(o - c)/tau + c)
  const OrderedRates ord{0.5, 0.0, 0.0};
  Pose p;
  BodyRates r;
  BodyMotionStep s = tick(p, r, ord);
  EXPECT_NEAR(s.rates.trans.x(), 0.02, 1e-15);
  EXPECT_EQ(s.ordered.trans.x(), 0.5);
  // the body moves by vx*dt in earth x in that tick: 0.02 * 0.01 = 2e-4 m
  EXPECT_NEAR(s.pose.position.x(), 2e-4, 1e-15);
  p = s.pose;
  r = s.rates;
  for (int n = 2; n <= 200; ++n) {
    s = tick(p, r, ord);
    p = s.pose;
    r = s.rates;
    EXPECT_NEAR(r.trans.x(), 0.5 * (1.0 - std::pow(1.0 - 0.01 / 0.25, n)), 1e-12) << n;
    EXPECT_EQ(r.trans.y(), 0.0);
    EXPECT_EQ(r.rot.z(), 0.0);
  }
}

TEST(BodyMotionStep, LateralAndYawUseTau3) {
  // tau3 = 0.5 s: vy 0.4 -> 0.01 * 0.4 / 0.5 = 0.008 m/s; wz 0.2 -> 0.004 rad/s after one tick
  const OrderedRates ord{0.0, 0.4, 0.2};
  BodyRates r;
  Pose p;
  BodyMotionStep s = tick(p, r, ord);
  EXPECT_NEAR(s.rates.trans.y(), 0.008, 1e-15);
  EXPECT_NEAR(s.rates.rot.z(), 0.004, 1e-15);
  EXPECT_EQ(s.rates.trans.x(), 0.0);
  // yaw integrates wz: 0.004 * 0.01
  EXPECT_NEAR(s.pose.yaw, 4e-5, 1e-15);
  for (int n = 2; n <= 100; ++n) {
    p = s.pose;
    r = s.rates;
    s = tick(p, r, ord);
    const double f = 1.0 - std::pow(1.0 - 0.01 / 0.5, n);
    EXPECT_NEAR(s.rates.trans.y(), 0.4 * f, 1e-12) << n;
    EXPECT_NEAR(s.rates.rot.z(), 0.2 * f, 1e-12) << n;
  }
}

TEST(BodyMotionStep, AltitudeRegulation) {
  // z = 1.5: vz = ka (H0 - z) = (1.6 - 1.5) / 0.1 = 1.0 m/s (regulated axis, no filter)
  Pose p;
  p.position.z() = 1.5;
  BodyRates r;
  BodyMotionStep s = tick(p, r, OrderedRates{});
  EXPECT_NEAR(s.ordered.trans.z(), 1.0, 1e-12);
  EXPECT_NEAR(s.rates.trans.z(), 1.0, 1e-12);
  EXPECT_NEAR(s.earth_velocity.z(), 1.0, 1e-12);
  EXPECT_NEAR(s.pose.position.z(), 1.51, 1e-12);  // error 0.1 -> 0.09 (factor 1 - dt/tau1 = 0.9)
  double err = 1.6 - s.pose.position.z();
  for (int k = 2; k <= 100; ++k) {
    p = s.pose;
    r = s.rates;
    s = tick(p, r, OrderedRates{});
    const double e = 1.6 - s.pose.position.z();
    EXPECT_GT(e, 0.0) << k;  // no overshoot
    EXPECT_LT(e, err) << k;  // monotonic decay
    EXPECT_NEAR(e, 0.1 * std::pow(0.9, k), 1e-12) << k;
    err = e;
  }
  // from above: z = 1.7 -> vz = -1.0
  Pose hi;
  hi.position.z() = 1.7;
  EXPECT_NEAR(tick(hi, BodyRates{}, OrderedRates{}).rates.trans.z(), -1.0, 1e-12);
}

void attitude_decays(bool roll_axis, double a0) {
  Pose p;
  (roll_axis ? p.roll : p.pitch) = a0;
  BodyRates r;
  double prev = a0;
  // 60 ticks: the error stays above the library's 1e-5 axis deadband (|k| undefined below it)
  for (int k = 1; k <= 60; ++k) {
    const BodyMotionStep s = tick(p, r, OrderedRates{});
    p = s.pose;
    r = s.rates;
    const double a = roll_axis ? p.roll : p.pitch;
    const double other = roll_axis ? p.pitch : p.roll;
    EXPECT_GT(a * a0, 0.0) << "sign change at tick " << k;
    EXPECT_LT(std::abs(a), std::abs(prev)) << k;
    EXPECT_NEAR(other, 0.0, 1e-15) << k;
    if (k == 1) {
      // gamma = |a0|, omega = ka gamma k: the angle shrinks by dt/tau1 = 10 % in the first tick
      EXPECT_NEAR(a, 0.9 * a0, 1e-12);
    }
    prev = a;
  }
  // gamma = acos(n.z) loses ~1e-16/gamma per tick near level: tolerance 1e-11 rad
  EXPECT_NEAR(prev, a0 * std::pow(0.9, 60), 1e-11);  // 0.9^60 = 1.8e-3
}

TEST(BodyMotionStep, RollRegulatedToZero) {
  attitude_decays(true, 0.05);
  attitude_decays(true, -0.05);
  // first tick: wx = -ka * 0.05 = -0.5 rad/s
  Pose p;
  p.roll = 0.05;
  const BodyMotionStep s = tick(p, BodyRates{}, OrderedRates{});
  EXPECT_NEAR(s.rates.rot.x(), -0.5, 1e-12);
  EXPECT_NEAR(s.rates.rot.y(), 0.0, 1e-15);
}

TEST(BodyMotionStep, PitchRegulatedToZero) {
  attitude_decays(false, 0.05);
  attitude_decays(false, -0.05);
  Pose p;
  p.pitch = 0.05;
  const BodyMotionStep s = tick(p, BodyRates{}, OrderedRates{});
  EXPECT_NEAR(s.rates.rot.y(), -0.5, 1e-12);
  EXPECT_NEAR(s.rates.rot.x(), 0.0, 1e-15);
}

TEST(BodyMotionStep, EarthVelocityIsRTimesBodyVelocity) {
  // yaw 0.7, body vx = 1 held (current = ordered = 1): v_E = (cos 0.7, sin 0.7, 0)
  Pose p;
  p.yaw = 0.7;
  BodyRates cur;
  cur.trans.x() = 1.0;
  const BodyMotionStep s = tick(p, cur, OrderedRates{1.0, 0.0, 0.0});
  EXPECT_NEAR(s.rates.trans.x(), 1.0, 1e-15);
  EXPECT_NEAR(s.earth_velocity.x(), std::cos(0.7), 1e-15);
  EXPECT_NEAR(s.earth_velocity.y(), std::sin(0.7), 1e-15);
  EXPECT_NEAR(s.earth_velocity.z(), 0.0, 1e-15);
  EXPECT_NEAR(s.pose.position.x(), 0.01 * std::cos(0.7), 1e-15);
  EXPECT_NEAR(s.pose.position.y(), 0.01 * std::sin(0.7), 1e-15);
  // body vy = 1 at yaw 0.7: (-sin 0.7, cos 0.7, 0)
  BodyRates cy;
  cy.trans.y() = 1.0;
  const BodyMotionStep sy = tick(p, cy, OrderedRates{0.0, 1.0, 0.0});
  EXPECT_NEAR(sy.earth_velocity.x(), -std::sin(0.7), 1e-15);
  EXPECT_NEAR(sy.earth_velocity.y(), std::cos(0.7), 1e-15);
  // h / invh belong to the new pose
  EXPECT_LT((s.h - homogeneous_transform(s.pose)).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((s.h * s.invh - Mat4::Identity()).cwiseAbs().maxCoeff(), 1e-12);
}

}  // namespace
}  // namespace asv
