// Tests for steering.{hpp,cpp} (steering.c, thesis eqs. 3.1-3.13; docs/conventions.md "Steering": head at
// centre + HALFLENGTH (cos, sin)(yaw), centroid of legs 3..6, azimuth difference wrapped).
// The expected values are recomputed here with the thesis formulas, independently of the library.
#include <gtest/gtest.h>

#include <cmath>

#include "asv/steering.hpp"

namespace asv {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kHL = 1.55;  // HALFLENGTH [m]
constexpr double kDt = 0.01;  // DELTA_TIME [s]

// init.c footholds (earth frame, body at the origin, yaw 0): x = CWV centre +- LENGTH/12
// (+ for legs 1, 4, 5; - for 2, 3, 6), y = CWV centre, z = 0. LENGTH/12 = 3.10/12 = 0.258333 m.
//   leg 1 ( 1.55 + 0.258333,  0.95)   leg 2 ( 1.55 - 0.258333, -0.95)
//   leg 3 ( 0    - 0.258333,  0.95)   leg 4 ( 0    + 0.258333, -0.95)
//   leg 5 (-1.55 + 0.258333,  0.95)   leg 6 (-1.55 - 0.258333, -0.95)
// Centroid of legs 3..6: x = (-0.258333 + 0.258333 - 1.291667 - 1.808333)/4 = -3.10/4 = -0.775, y = 0.
PerLeg<Vec3> init_footholds() {
  const double d = 3.10 / 12.0;
  return {Vec3(1.55 + d, 0.95, 0.0), Vec3(1.55 - d, -0.95, 0.0), Vec3(0.0 - d, 0.95, 0.0),
          Vec3(0.0 + d, -0.95, 0.0), Vec3(-1.55 + d, 0.95, 0.0), Vec3(-1.55 - d, -0.95, 0.0)};
}

PerLeg<Vec3> rotated(const PerLeg<Vec3>& fh, double yaw, const Vec3& shift) {
  PerLeg<Vec3> out;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  for (int i = 0; i < kNumLegs; ++i) out[i] = r * fh[i] + shift;
  return out;
}

struct Hand {
  double vx, vy, wz, dyaw;
  double dhx, dhy, cx, cy;
};

// eqs. 3.1-3.13 by hand
Hand by_hand(double px, double py, double yaw, double speed, double heading, const PerLeg<Vec3>& fh) {
  Hand h{};
  const double hx = px + kHL * std::cos(yaw), hy = py + kHL * std::sin(yaw);  // steering point
  h.dhx = hx + kDt * speed * std::cos(heading + yaw);                         // eq. 3.1-3.3
  h.dhy = hy + kDt * speed * std::sin(heading + yaw);
  h.cx = (fh[2].x() + fh[3].x() + fh[4].x() + fh[5].x()) / 4.0;  // legs 3..6
  h.cy = (fh[2].y() + fh[3].y() + fh[4].y() + fh[5].y()) / 4.0;
  h.dyaw = std::atan2(h.dhy - h.cy, h.dhx - h.cx);  // eq. 3.4
  double diff = h.dyaw - yaw;
  while (diff > kPi) diff -= 2 * kPi;
  while (diff <= -kPi) diff += 2 * kPi;
  const double dcgx = h.dhx - kHL * std::cos(h.dyaw), dcgy = h.dhy - kHL * std::sin(h.dyaw);  // eq. 3.5-3.7
  const double xd = (dcgx - px) / kDt, yd = (dcgy - py) / kDt;                                // eq. 3.8-3.10
  h.vx = std::cos(yaw) * xd + std::sin(yaw) * yd;                                             // eq. 3.11
  h.vy = std::cos(yaw) * yd - std::sin(yaw) * xd;                                             // eq. 3.12
  h.wz = diff / kDt;                                                                          // eq. 3.13
  return h;
}

Pose pose_at(double x, double y, double yaw) {
  Pose p;
  p.position = Vec3(x, y, 1.60);
  p.yaw = yaw;
  return p;
}

TEST(Steering, ZeroSpeedOrdersNothing) {
  // desired head = head = (1.55, 0); desired yaw = atan2(0, 1.55 + 0.775) = 0; desired CG = (0, 0)
  const SteeringResult s = steering_conversion(pose_at(0, 0, 0), 0.0, 0.0, init_footholds(), kDt);
  EXPECT_LT(std::abs(s.ordered.vx), 1e-12);
  EXPECT_LT(std::abs(s.ordered.vy), 1e-12);
  EXPECT_LT(std::abs(s.ordered.wz), 1e-12);
  EXPECT_NEAR(s.head.x(), 1.55, 1e-15);
  EXPECT_NEAR(s.head.y(), 0.0, 1e-15);
  EXPECT_NEAR(s.foothold_centroid.x(), -0.775, 1e-15);
  EXPECT_NEAR(s.foothold_centroid.y(), 0.0, 1e-15);
  // zero speed with a heading: still nothing
  const SteeringResult s2 = steering_conversion(pose_at(0, 0, 0), 0.0, 0.3, init_footholds(), kDt);
  EXPECT_LT(std::abs(s2.ordered.vx) + std::abs(s2.ordered.vy) + std::abs(s2.ordered.wz), 1e-12);
}

TEST(Steering, StraightAhead) {
  // speed 0.5, heading 0: desired head (1.555, 0), desired yaw 0, desired CG (0.005, 0) -> vx = 0.5
  const SteeringResult s = steering_conversion(pose_at(0, 0, 0), 0.5, 0.0, init_footholds(), kDt);
  EXPECT_NEAR(s.ordered.vx, 0.5, 1e-9);
  EXPECT_LT(std::abs(s.ordered.vy), 1e-12);
  EXPECT_LT(std::abs(s.ordered.wz), 1e-12);
  EXPECT_NEAR(s.desired_head.x(), 1.555, 1e-12);
  EXPECT_NEAR(s.desired_head.y(), 0.0, 1e-15);
  EXPECT_NEAR(s.desired_yaw, 0.0, 1e-15);
}

TEST(Steering, HeadingLeftTurnsLeft) {
  // speed 0.5, heading 0.2 rad, body at the origin, yaw 0, init.c footholds:
  //   desired head  = (1.55 + 0.005 cos 0.2, 0.005 sin 0.2) = (1.5549003329, 0.0009933467)
  //   desired yaw   = atan2(0.0009933467, 1.5549003329 + 0.775) = 4.263472e-4 rad
  //   wz            = 4.263472e-4 / 0.01 = 0.04263472 rad/s  (> 0: a left turn)
  //   desired CG    = desired head - 1.55 (cos, sin)(4.263472e-4) = (0.0049004738, 0.0003325084)
  //   vx, vy        = desired CG / 0.01 = (0.49004738, 0.03325084) m/s
  const SteeringResult s = steering_conversion(pose_at(0, 0, 0), 0.5, 0.2, init_footholds(), kDt);
  const Hand h = by_hand(0, 0, 0, 0.5, 0.2, init_footholds());
  EXPECT_GT(s.ordered.wz, 0.0);
  EXPECT_NEAR(h.wz, 0.04263472474618571, 1e-9);
  EXPECT_NEAR(h.vx, 0.4900473762484925, 1e-9);
  EXPECT_NEAR(h.vy, 0.03325084404297394, 1e-9);
  EXPECT_NEAR(s.ordered.wz, h.wz, 1e-9);
  EXPECT_NEAR(s.ordered.vx, h.vx, 1e-9);
  EXPECT_NEAR(s.ordered.vy, h.vy, 1e-9);
  EXPECT_NEAR(s.desired_yaw, h.dyaw, 1e-12);
  EXPECT_NEAR(s.desired_head.x(), h.dhx, 1e-12);
  EXPECT_NEAR(s.desired_head.y(), h.dhy, 1e-12);
  // right heading mirrors it
  const SteeringResult r = steering_conversion(pose_at(0, 0, 0), 0.5, -0.2, init_footholds(), kDt);
  EXPECT_NEAR(r.ordered.wz, -h.wz, 1e-9);
  EXPECT_NEAR(r.ordered.vy, -h.vy, 1e-9);
  EXPECT_NEAR(r.ordered.vx, h.vx, 1e-9);
}

TEST(Steering, RotatedBodyGivesSameBodyRates) {
  // Body at (2, -1) with yaw 0.5 and the whole foothold pattern rotated with it: the body-frame
  // rates must equal the yaw-0 case (frame invariance of eqs. 3.1-3.13).
  const Vec3 shift(2.0, -1.0, 0.0);
  const PerLeg<Vec3> fh = rotated(init_footholds(), 0.5, shift);
  const SteeringResult s = steering_conversion(pose_at(2.0, -1.0, 0.5), 0.5, 0.2, fh, kDt);
  const Hand h = by_hand(2.0, -1.0, 0.5, 0.5, 0.2, fh);
  EXPECT_NEAR(s.ordered.vx, h.vx, 1e-9);
  EXPECT_NEAR(s.ordered.vy, h.vy, 1e-9);
  EXPECT_NEAR(s.ordered.wz, h.wz, 1e-9);
  EXPECT_NEAR(s.ordered.vx, 0.4900473762484925, 1e-9);
  EXPECT_NEAR(s.ordered.vy, 0.03325084404297394, 1e-9);
  EXPECT_NEAR(s.ordered.wz, 0.04263472474618571, 1e-9);
  // head = (2 + 1.55 cos 0.5, -1 + 1.55 sin 0.5): the '+' reading of L2128
  EXPECT_NEAR(s.head.x(), 2.0 + 1.55 * std::cos(0.5), 1e-12);
  EXPECT_NEAR(s.head.y(), -1.0 + 1.55 * std::sin(0.5), 1e-12);
  // desired yaw ~ 0.5 + 4.263e-4
  EXPECT_NEAR(s.desired_yaw, 0.5004263472474618, 1e-9);
  // straight ahead in the rotated frame: vx = 0.5, vy = wz = 0
  const SteeringResult st = steering_conversion(pose_at(2.0, -1.0, 0.5), 0.5, 0.0, fh, kDt);
  EXPECT_NEAR(st.ordered.vx, 0.5, 1e-9);
  EXPECT_NEAR(st.ordered.vy, 0.0, 1e-9);
  EXPECT_NEAR(st.ordered.wz, 0.0, 1e-9);
}

TEST(Steering, UsesOnlyLegs3To6ForTheCentroid) {
  PerLeg<Vec3> fh = init_footholds();
  const SteeringResult a = steering_conversion(pose_at(0, 0, 0), 0.5, 0.2, fh, kDt);
  fh[0] = Vec3(50.0, 30.0, 0.0);
  fh[1] = Vec3(-40.0, 20.0, 0.0);
  const SteeringResult b = steering_conversion(pose_at(0, 0, 0), 0.5, 0.2, fh, kDt);
  EXPECT_EQ(a.ordered.vx, b.ordered.vx);
  EXPECT_EQ(a.ordered.vy, b.ordered.vy);
  EXPECT_EQ(a.ordered.wz, b.ordered.wz);
  // an asymmetric centroid (legs 3..6 shifted left by 0.4 m) turns the body right at zero heading:
  // centroid (-0.775, 0.4): desired yaw = atan2(-0.4, 2.33) < 0 -> wz < 0 (body yaws towards the
  // line from the centroid to the head, which now points right)
  for (int i = 2; i < 6; ++i) fh[i].y() += 0.4;
  const SteeringResult c = steering_conversion(pose_at(0, 0, 0), 0.5, 0.0, fh, kDt);
  const Hand h = by_hand(0, 0, 0, 0.5, 0.0, fh);
  EXPECT_NEAR(h.dyaw, std::atan2(-0.4, 1.555 + 0.775), 1e-12);
  EXPECT_NEAR(c.ordered.wz, h.wz, 1e-9);
  EXPECT_LT(c.ordered.wz, 0.0);
}

TEST(Steering, WrapsTheAzimuthDifference) {
  // body yaw just below +pi, pattern rotated with it: desired yaw comes out of atan2 near -pi;
  // without wrapping wz would be ~ -2 pi / dt.
  const double yaw = kPi - 1e-4;
  const PerLeg<Vec3> fh = rotated(init_footholds(), yaw, Vec3::Zero());
  const SteeringResult s = steering_conversion(pose_at(0, 0, yaw), 0.5, 0.2, fh, kDt);
  EXPECT_LT(s.desired_yaw, 0.0);  // atan2 wrapped past pi
  EXPECT_NEAR(s.ordered.wz, 0.04263472474618571, 1e-7);
  EXPECT_NEAR(s.ordered.vx, 0.4900473762484925, 1e-7);
}

TEST(Steering, WrapAngle) {
  EXPECT_EQ(wrap_angle(0.0), 0.0);
  EXPECT_NEAR(wrap_angle(0.5), 0.5, 1e-15);
  EXPECT_NEAR(wrap_angle(-0.5), -0.5, 1e-15);
  // boundaries: +pi stays +pi, -pi maps to +pi (the interval is (-pi, pi])
  EXPECT_EQ(wrap_angle(kPi), kPi);
  EXPECT_EQ(wrap_angle(-kPi), kPi);
  EXPECT_NEAR(wrap_angle(kPi + 0.1), -kPi + 0.1, 1e-14);
  EXPECT_NEAR(wrap_angle(-kPi - 0.1), kPi - 0.1, 1e-14);
  EXPECT_NEAR(wrap_angle(-kPi + 1e-9), -kPi + 1e-9, 1e-14);
  EXPECT_NEAR(wrap_angle(2 * kPi), 0.0, 1e-14);
  EXPECT_NEAR(wrap_angle(7.0), 7.0 - 2 * kPi, 1e-14);
  EXPECT_NEAR(wrap_angle(-7.0), -7.0 + 2 * kPi, 1e-14);
  for (int k = -20; k <= 20; ++k) {
    const double a = 0.37 * k;
    const double w = wrap_angle(a);
    EXPECT_GT(w, -kPi) << a;
    EXPECT_LE(w, kPi) << a;
    const double turns = (a - w) / (2 * kPi);
    EXPECT_NEAR(turns, std::round(turns), 1e-12) << a;
  }
  // 3 pi is not exactly representable: within one ulp of +pi, and never -pi
  EXPECT_NEAR(wrap_angle(3 * kPi), kPi, 1e-15);
  EXPECT_NEAR(wrap_angle(-3 * kPi), kPi, 1e-15);
}

}  // namespace
}  // namespace asv
