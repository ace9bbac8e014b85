// Tests for leg_kinematics.{hpp,cpp}: thesis eqs. 3.40-3.52 and the walk.c display section
// (listing L1070-L1125), with the readings of docs/conventions.md (d1 eq. 3.46 with +z^2, theta signs +left/-right,
// rear legs rotated 180 deg, alpha by the law of cosines, gamma in the listing's atan(dx/dz) form).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "asv/leg_kinematics.hpp"

namespace asv {
namespace {

using namespace thesis;
constexpr double kPi = 3.14159265358979323846;

// n^3 grid over a box, corners included (n >= 2).
std::vector<Vec3> grid(const WorkingVolume& v, int n) {
  std::vector<Vec3> pts;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        pts.emplace_back(v.x.min + (v.x.max - v.x.min) * i / (n - 1), v.y.min + (v.y.max - v.y.min) * j / (n - 1),
                         v.z.min + (v.z.max - v.z.min) * k / (n - 1));
  return pts;
}

double dist(const BaseplatePoint& a, const BaseplatePoint& b) { return std::hypot(a.u - b.u, a.v - b.v); }

TEST(LegKinematics, HipPositions) {
  EXPECT_TRUE(hip_position(1).isApprox(Vec3(1.55, 0.50, 0.23)));
  EXPECT_TRUE(hip_position(2).isApprox(Vec3(1.55, -0.50, 0.23)));
  EXPECT_NEAR(hip_position(3).norm(), std::hypot(0.50, 0.23), 1e-15);
  EXPECT_TRUE(hip_position(6).isApprox(Vec3(-1.55, -0.50, 0.23)));
  EXPECT_THROW(hip_position(0), std::invalid_argument);
  EXPECT_THROW(inverse_kinematics(7, Vec3::Zero()), std::invalid_argument);
}

TEST(LegKinematics, RoundTripOverFullVolume) {
  for (int leg = 1; leg <= 6; ++leg) {
    const WorkingVolume fv = full_working_volume(leg);
    int n = 0;
    double worst = 0.0;
    for (const Vec3& p : grid(fv, 9)) {  // 9x9x9, corners included
      ASSERT_TRUE(ik_reachable(leg, p));
      const JointValues q = inverse_kinematics(leg, p);
      ASSERT_TRUE(std::isfinite(q.d1) && std::isfinite(q.d2) && std::isfinite(q.theta));
      const Vec3 back = forward_kinematics(leg, q);
      worst = std::max(worst, (back - p).norm());
      EXPECT_LT((back - p).norm(), 1e-9) << "leg " << leg << " p " << p.transpose();
      const JointValues q2 = inverse_kinematics(leg, back);
      EXPECT_NEAR(q2.d1, q.d1, 1e-9);
      EXPECT_NEAR(q2.d2, q.d2, 1e-9);
      EXPECT_NEAR(q2.theta, q.theta, 1e-9);
      ++n;
    }
    EXPECT_EQ(n, 729);
    EXPECT_LT(worst, 1e-12) << "leg " << leg;
  }
}

TEST(LegKinematics, IkOfFkOverJointGrid) {
  // IK(FK(q)) = q for joints spanning the limits.
  for (int leg = 1; leg <= 6; ++leg) {
    const JointLimits& L = joint_limits(leg);
    for (int i = 0; i <= 6; ++i)
      for (int j = 0; j <= 6; ++j)
        for (int k = 0; k <= 6; ++k) {
          const JointValues q{L.d1.min + (L.d1.max - L.d1.min) * i / 6.0, L.d2.min + (L.d2.max - L.d2.min) * j / 6.0,
                              L.theta.min + (L.theta.max - L.theta.min) * k / 6.0};
          const JointValues r = inverse_kinematics(leg, forward_kinematics(leg, q));
          EXPECT_NEAR(r.d1, q.d1, 1e-12);
          EXPECT_NEAR(r.d2, q.d2, 1e-12);
          EXPECT_NEAR(r.theta, q.theta, 1e-12);
        }
  }
}

TEST(LegKinematics, KnownValuesAtConstrainedCentres) {
  // Every centre is 0.45 m outboard of its hip, at x = hx, z = -1.60:
  // ly = +-(0.95 - 0.50) = +-0.45, lz = -1.60 - 0.23 = -1.83, d2 = 0.
  // a = sqrt(0.45^2 + 1.83^2 - 0.32^2) = sqrt(0.2025 + 3.3489 - 0.1024) = sqrt(3.4490) = 1.857149
  // d1 = (a - 5*0.24)/4 = (1.857149 - 1.2)/4 = 0.164287
  // theta (left) = asin((a*0.45 + 0.32*(-1.83))/(a^2 + 0.32^2)) = asin((0.835717 - 0.5856)/3.5514)
  //              = asin(0.070428) = 0.070486 rad (4.04 deg); right legs: -0.070486
  const double a = std::sqrt(0.2025 + 3.3489 - 0.1024);
  const double d1 = (a - 1.2) / 4.0;
  const double th = std::asin((a * 0.45 + 0.32 * -1.83) / (a * a + 0.32 * 0.32));
  EXPECT_NEAR(a, 1.857149, 1e-6);
  EXPECT_NEAR(d1, 0.164287, 1e-6);
  EXPECT_NEAR(th, 0.070486, 1e-6);
  for (int leg = 1; leg <= 6; ++leg) {
    const Vec3 c = constrained_working_volume(leg).center();
    const JointValues q = inverse_kinematics(leg, c);
    EXPECT_NEAR(q.d2, 0.0, 1e-15) << leg;
    EXPECT_NEAR(q.d1, d1, 1e-14) << leg;
    EXPECT_NEAR(q.theta, is_left(leg) ? th : -th, 1e-14) << leg;
    EXPECT_LT((forward_kinematics(leg, JointValues{d1, 0.0, is_left(leg) ? th : -th}) - c).norm(), 1e-12);
  }
  // A front-left foot 0.5 m ahead of the hip, 1.0 m out, 1.2 m below body centre:
  // d2 = 0.5/5 = 0.1; ly = 0.5, lz = -1.43, a = sqrt(0.25 + 2.0449 - 0.1024) = sqrt(2.1925) = 1.480709
  const JointValues q = inverse_kinematics(1, Vec3(2.05, 1.0, -1.2));
  EXPECT_NEAR(q.d2, 0.1, 1e-15);
  EXPECT_NEAR(q.d1, (std::sqrt(2.1925) - 1.2) / 4.0, 1e-15);
  EXPECT_NEAR(q.d1, 0.070177, 1e-6);
  // Rear leg 5 at x = -2.05 (0.5 m behind its hip): rotated 180 deg, legcoord_x = hx - x = +0.5, d2 = +0.1
  EXPECT_NEAR(inverse_kinematics(5, Vec3(-2.05, 1.0, -1.2)).d2, 0.1, 1e-15);
  EXPECT_NEAR(forward_kinematics(5, JointValues{0.0, 0.1, 0.0}).x(), -1.55 - 0.5, 1e-15);
  EXPECT_NEAR(forward_kinematics(3, JointValues{0.0, 0.1, 0.0}).x(), 0.5, 1e-15);
  // Straight leg (theta = 0, d1 = 0): foot at hip + (0, l4, -5 L3) = (1.55, 0.82, -0.97) for leg 1
  EXPECT_TRUE(forward_kinematics(1, JointValues{0.0, 0.0, 0.0}).isApprox(Vec3(1.55, 0.82, 0.23 - 1.2), 1e-15));
  EXPECT_TRUE(forward_kinematics(2, JointValues{0.0, 0.0, 0.0}).isApprox(Vec3(1.55, -0.82, 0.23 - 1.2), 1e-15));
}

TEST(LegKinematics, MirrorAndRearSymmetry) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int pair = 0; pair < 3; ++pair) {
    const int left = 1 + 2 * pair, right = left + 1;
    const WorkingVolume fv = full_working_volume(left);
    for (int n = 0; n < 500; ++n) {
      const Vec3 p(fv.x.min + u(rng) * fv.x.width(), fv.y.min + u(rng) * fv.y.width(),
                   fv.z.min + u(rng) * fv.z.width());
      const Vec3 m(p.x(), -p.y(), p.z());
      ASSERT_TRUE(full_working_volume(right).contains(m));
      const JointValues ql = inverse_kinematics(left, p), qr = inverse_kinematics(right, m);
      EXPECT_NEAR(qr.d1, ql.d1, 1e-14);
      EXPECT_NEAR(qr.d2, ql.d2, 1e-15);
      EXPECT_NEAR(qr.theta, -ql.theta, 1e-14);
      // rear legs: a foot dx ahead of the front hip and dx behind the rear hip give the same d2
      if (left == 1) {
        const double dx = p.x() - kHipX[0];
        const Vec3 rear(kHipX[4] - dx, p.y(), p.z());
        const JointValues q5 = inverse_kinematics(5, rear);
        EXPECT_NEAR(q5.d2, ql.d2, 1e-15);
        EXPECT_NEAR(q5.d1, ql.d1, 1e-15);
        EXPECT_NEAR(q5.theta, ql.theta, 1e-15);
        // middle leg: d2 = (x - 0)/5
        EXPECT_NEAR(inverse_kinematics(3, Vec3(dx, p.y(), p.z())).d2, dx / 5.0, 1e-15);
      }
    }
  }
}

TEST(LegKinematics, BaseplateFootMapsToForwardKinematics) {
  for (int leg = 1; leg <= 6; ++leg) {
    for (const Vec3& p : grid(full_working_volume(leg), 5)) {
      const JointValues q = inverse_kinematics(leg, p);
      const BaseplatePoint f = baseplate_foot(q);
      EXPECT_NEAR(f.u, 5.0 * q.d2, 1e-15);
      EXPECT_NEAR(f.v, -(5.0 * kL3 + 4.0 * q.d1), 1e-15);
      EXPECT_LT((baseplate_to_body(leg, q.theta, f) - forward_kinematics(leg, q)).norm(), 1e-14);
      EXPECT_LT((baseplate_to_body(leg, q.theta, f) - p).norm(), 1e-12);
    }
  }
}

TEST(LegKinematics, ThighAngleAndKneeAtCentre) {
  // Centre of every volume: d2 = 0, d1 = 0.164287, so L3 + d1 = r = 0.404287 and
  // cos = (L1^2 - L6^2 + r^2)/(2 L1 r) = (0.04 - 0.09 + 0.163450)/(0.4 * 0.404287) = 0.701531,
  // alpha = pi/2 - 0 - acos(0.701531) = 1.570796 - 0.793252 = 0.777544 rad (44.55 deg).
  const double d1 = (std::sqrt(3.4490) - 1.2) / 4.0;
  const double r = kL3 + d1;
  const double c = (0.04 - 0.09 + r * r) / (0.4 * r);
  const double alpha = kPi / 2.0 - std::acos(c);
  EXPECT_NEAR(c, 0.701531, 1e-6);
  EXPECT_NEAR(alpha, 0.777544, 1e-6);
  // knee (baseplate) = (1.02 cos alpha, -(1.02 sin alpha - d1)) = (0.726891, -0.551275)
  // foot (baseplate) = (0, -(1.2 + 4 d1)) = (0, -1.857148); gamma = atan(0.726891/1.305873) = 0.507921
  const double ku = 1.02 * std::cos(alpha), kv = -(1.02 * std::sin(alpha) - d1);
  const double gamma = std::atan(ku / (kv + 1.2 + 4.0 * d1));
  EXPECT_NEAR(ku, 0.726891, 1e-6);
  EXPECT_NEAR(kv, -0.551275, 1e-6);
  EXPECT_NEAR(gamma, 0.507921, 1e-6);
  for (int leg = 1; leg <= 6; ++leg) {
    const Vec3 centre = constrained_working_volume(leg).center();
    const JointValues q = inverse_kinematics(leg, centre);
    const std::optional<Linkage> lk = linkage(leg, q);
    ASSERT_TRUE(lk.has_value());
    EXPECT_NEAR(lk->alpha, alpha, 1e-12);
    EXPECT_NEAR(lk->gamma, gamma, 1e-12);
    // knee in the body frame: x = hx +- ku, y = hy - kv sin th + l4 cos th, z = hz + kv cos th + l4 sin th
    const Vec3 h = hip_position(leg);
    const double l4 = kL4Signed[leg - 1], s = std::sin(q.theta), co = std::cos(q.theta);
    const Vec3 knee(is_rear(leg) ? h.x() - ku : h.x() + ku, h.y() - kv * s + l4 * co, h.z() + kv * co + l4 * s);
    EXPECT_LT((lk->knee - knee).norm(), 1e-12) << leg;
    // eqs. 3.50-3.51: y_k = (L2 sin a - d1) sin th + l4 cos th + hy, z_k = l4 sin th - (L2 sin a - d1) cos th (+ hz)
    const double w = kL2 * std::sin(alpha) - d1;
    EXPECT_NEAR(lk->knee.y(), w * s + l4 * co + h.y(), 1e-12);
    EXPECT_NEAR(lk->knee.z(), l4 * s - w * co + h.z(), 1e-12);
  }
}

TEST(LegKinematics, LinkageGeometryWhereItCloses) {
  // From the listing: thigh pivot at (0, d1) (translate(0,0,d1)), actuator end at (d2, -L3)
  // (translate(d2,0,-L3)), r = |actuator - pivot|; the thigh point P = pivot + L1 (cos a, -sin a)
  // closes the triangle (L1, L6, r): |P - actuator| = L6; the knee is on the thigh at L2 from the
  // pivot; the foot is the pantograph image pivot + 5 (actuator - pivot); gamma is the knee-foot
  // direction measured from the leg axis.
  int closed = 0, open = 0, knee_below = 0;
  auto cwv_contains = [](int leg, const Vec3& p) { return constrained_working_volume(leg).contains(p); };
  for (int leg = 1; leg <= 6; ++leg) {
    for (const Vec3& p : grid(full_working_volume(leg), 13)) {
      const JointValues q = inverse_kinematics(leg, p);
      const std::optional<Linkage> lk = linkage(leg, q);
      const std::optional<double> depth = linkage_closing_depth(leg, p.x(), p.y());
      ASSERT_TRUE(depth.has_value());
      if (!lk) {
        EXPECT_LT(p.z(), *depth + 1e-12) << "leg " << leg << " " << p.transpose();
        ++open;
        continue;
      }
      ++closed;
      EXPECT_GE(p.z(), *depth - 1e-12);
      ASSERT_TRUE(std::isfinite(lk->alpha) && std::isfinite(lk->gamma) && lk->knee.allFinite());
      const BaseplatePoint pivot = baseplate_thigh_pivot(q), act = baseplate_actuator(q), foot = baseplate_foot(q);
      const BaseplatePoint knee = baseplate_knee(q, lk->alpha);
      const double r = dist(pivot, act);
      EXPECT_NEAR(r * r, q.d2 * q.d2 + (kL3 + q.d1) * (kL3 + q.d1), 1e-14);
      EXPECT_GE(r, kL6 - kL1 - 1e-12);
      EXPECT_LE(r, kL6 + kL1 + 1e-12);
      const BaseplatePoint P{pivot.u + kL1 * std::cos(lk->alpha), pivot.v - kL1 * std::sin(lk->alpha)};
      EXPECT_NEAR(dist(P, act), kL6, 1e-12);
      EXPECT_NEAR(dist(knee, pivot), kL2, 1e-12);
      // P, pivot and knee collinear (P on the thigh)
      EXPECT_NEAR((P.u - pivot.u) * (knee.v - pivot.v) - (P.v - pivot.v) * (knee.u - pivot.u), 0.0, 1e-12);
      EXPECT_NEAR(foot.u, pivot.u + 5.0 * (act.u - pivot.u), 1e-14);
      EXPECT_NEAR(foot.v, pivot.v + 5.0 * (act.v - pivot.v), 1e-14);
      // gamma: atan(dx/dz) of knee - foot (listing L1122-L1124) wherever the knee is above the
      // foot, which holds over every constrained volume; only along the top rear edge of the full
      // volume (z = -0.625, d2 = -0.155) the knee dips up to 11 mm below the foot, and gamma is the
      // atan2 continuation just beyond +-pi/2 (the listing's atan would flip the shank by pi).
      const double dz = knee.v - foot.v;
      if (dz > 0.0) {
        EXPECT_NEAR(lk->gamma, std::atan((knee.u - foot.u) / dz), 1e-14);
      } else {
        ++knee_below;
        EXPECT_FALSE(constrained_working_volume(leg).contains(p));
        EXPECT_GT(p.z(), -0.65);
        EXPECT_GT(dz, -0.012);
        EXPECT_GT(std::abs(lk->gamma), kPi / 2.0);
        EXPECT_LT(std::abs(lk->gamma), kPi / 2.0 + 0.01);
      }
      EXPECT_NEAR(lk->gamma, std::atan2(knee.u - foot.u, dz), 1e-15);
      if (cwv_contains(leg, p)) {
        EXPECT_GT(dz, 0.1);
      }
      // knee mapped to the body frame by the same map as the foot: the knee-foot distance survives
      const Vec3 fb = forward_kinematics(leg, q);
      EXPECT_NEAR((lk->knee - fb).norm(), dist(knee, foot), 1e-12);
      EXPECT_LT((lk->knee - baseplate_to_body(leg, q.theta, knee)).norm(), 1e-15);
    }
  }
  EXPECT_GT(closed, 0);
  EXPECT_LT(knee_below, closed / 100);
  EXPECT_GT(open, 0);  // the deep part of every full (and constrained) volume does not close
}

TEST(LegKinematics, ClosingDepth) {
  // Centre column of every volume: d2 = 0, |ly| = 0.45. The linkage opens where r = L1 + L6 = 0.5:
  // L3 + d1 = 0.5, d1 = 0.26, a = 1.2 + 4*0.26 = 2.24, lz = -sqrt(2.24^2 + 0.32^2 - 0.45^2)
  // = -sqrt(5.0176 + 0.1024 - 0.2025) = -sqrt(4.9175) = -2.217544, z = 0.23 - 2.217544 = -1.987544 m.
  const double zc = 0.23 - std::sqrt(4.9175);
  EXPECT_NEAR(zc, -1.987544, 1e-6);
  for (int leg = 1; leg <= 6; ++leg) {
    const Vec3 c = constrained_working_volume(leg).center();
    const std::optional<double> depth = linkage_closing_depth(leg, c.x(), c.y());
    ASSERT_TRUE(depth.has_value());
    EXPECT_NEAR(*depth, zc, 1e-12) << leg;
    EXPECT_TRUE(linkage(leg, inverse_kinematics(leg, Vec3(c.x(), c.y(), zc + 1e-9))).has_value());
    EXPECT_FALSE(linkage(leg, inverse_kinematics(leg, Vec3(c.x(), c.y(), zc - 1e-9))).has_value());
    // at the depth itself the acos argument is 1: alpha = pi/2 - atan(0) - 0
    const std::optional<Linkage> at = linkage(leg, inverse_kinematics(leg, Vec3(c.x(), c.y(), zc)));
    ASSERT_TRUE(at.has_value());
    EXPECT_NEAR(at->alpha, kPi / 2.0, 1e-6);
    // the level-ground band (-1.60 .. -1.20 m) closes; the bottom of the volume (-2.40) does not
    for (double z : {-1.60, -1.40, -1.20, -0.80})
      EXPECT_TRUE(linkage(leg, inverse_kinematics(leg, Vec3(c.x(), c.y(), z))));
    EXPECT_FALSE(linkage(leg, inverse_kinematics(leg, Vec3(c.x(), c.y(), -2.40))));
  }
  // Worst column of the constrained volume: x at the front face (|d2| = 0.12), y outboard (|ly| = 0.81):
  // L3 + d1 = sqrt(0.25 - 0.0144) = 0.485386, a = 0.24 + 4*0.485386 = 2.181546,
  // z = 0.23 - sqrt(a^2 + 0.1024 - 0.6561) = 0.23 - sqrt(4.205442) = 0.23 - 2.050717 = -1.820717 m
  const double t = std::sqrt(0.25 - 0.0144), a = 0.24 + 4.0 * t;
  const double zw = 0.23 - std::sqrt(a * a + 0.1024 - 0.81 * 0.81);
  EXPECT_NEAR(zw, -1.820717, 1e-6);
  EXPECT_NEAR(*linkage_closing_depth(1, 2.15, 1.31), zw, 1e-12);
  EXPECT_NEAR(*linkage_closing_depth(6, -2.15, -1.31), zw, 1e-12);
}

TEST(LegKinematics, NoNanAnywhere) {
  // Below the closing depth, and even for joint values far outside any volume, linkage() returns
  // nullopt or finite numbers.
  for (int leg = 1; leg <= 6; ++leg) {
    for (double d1 = -0.5; d1 <= 1.5; d1 += 0.05)
      for (double d2 = -0.8; d2 <= 0.8; d2 += 0.05) {
        const std::optional<Linkage> lk = linkage(leg, JointValues{d1, d2, 0.3});
        if (lk) {
          EXPECT_TRUE(std::isfinite(lk->alpha) && std::isfinite(lk->gamma) && lk->knee.allFinite());
        }
      }
    EXPECT_FALSE(linkage(leg, JointValues{std::nan(""), 0.0, 0.0}).has_value());
    EXPECT_FALSE(linkage(leg, JointValues{-kL3, 0.0, 0.0}).has_value());  // L3 + d1 = 0
    // IK outside its domain (foot within L4 of the hip axis): finite, flagged by solve_leg
    const Vec3 bad = hip_position(leg) + Vec3(0.0, 0.05, -0.05);
    EXPECT_FALSE(ik_reachable(leg, bad));
    const LegSolution s = solve_leg(leg, bad, constrained_working_volume(leg));
    EXPECT_TRUE(std::isfinite(s.q.d1) && std::isfinite(s.q.theta));
    EXPECT_TRUE(s.ik_domain_error);
  }
}

TEST(LegKinematics, JointLimitTable) {
  // By hand (all legs): d2 = +-(0.60 + 0.175)/5 = +-0.155 m.
  // d1 min at the point of the top face nearest the hip axis: ly = 0 (the full y range 0.425..1.485
  // straddles hy = 0.50), lz = -0.625 - 0.23 = -0.855: d1 = (sqrt(0.855^2 - 0.32^2) - 1.2)/4 = -0.101785.
  // d1 max at the far bottom-outboard edge: ly = 0.985, lz = -2.805: d1 = (sqrt(0.985^2 + 2.805^2 - 0.32^2) - 1.2)/4
  // = 0.438912. theta (left): corners (ly, lz) = (-0.075, -0.855) and (0.985, -0.855); right legs mirrored.
  const double d1min = (std::sqrt(0.855 * 0.855 - 0.1024) - 1.2) / 4.0;
  const double d1max = (std::sqrt(0.985 * 0.985 + 2.805 * 2.805 - 0.1024) - 1.2) / 4.0;
  auto theta_left = [](double ly, double lz) {
    const double a = std::sqrt(ly * ly + lz * lz - 0.1024);
    return std::asin((a * ly + 0.32 * lz) / (a * a + 0.1024));
  };
  const double thmin = theta_left(-0.075, -0.855), thmax = theta_left(0.985, -0.855);
  EXPECT_NEAR(d1min, -0.101785, 1e-6);
  EXPECT_NEAR(d1max, 0.438912, 1e-6);
  EXPECT_NEAR(thmin, -0.469560, 1e-6);
  EXPECT_NEAR(thmax, 0.608064, 1e-6);
  for (int leg = 1; leg <= 6; ++leg) {
    const JointLimits& L = joint_limits(leg);
    EXPECT_NEAR(L.d2.min, -0.155, 1e-12);
    EXPECT_NEAR(L.d2.max, 0.155, 1e-12);
    EXPECT_NEAR(L.d1.min, d1min, 1e-12);
    EXPECT_NEAR(L.d1.max, d1max, 1e-12);
    EXPECT_NEAR(L.theta.min, is_left(leg) ? thmin : -thmax, 1e-12);
    EXPECT_NEAR(L.theta.max, is_left(leg) ? thmax : -thmin, 1e-12);
    EXPECT_EQ(&L, &joint_limits(leg));  // cached
  }
}

TEST(LegKinematics, JointLimitsBoundSampledJointsAndAreAttained) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int leg = 1; leg <= 6; ++leg) {
    const WorkingVolume fv = full_working_volume(leg);
    const JointLimits& L = joint_limits(leg);
    double mn[3] = {1e9, 1e9, 1e9}, mx[3] = {-1e9, -1e9, -1e9};
    auto take = [&](const Vec3& p) {
      const JointValues q = inverse_kinematics(leg, p);
      EXPECT_TRUE(L.within(q, 1e-12)) << "leg " << leg << " p " << p.transpose();
      const double v[3] = {q.d1, q.d2, q.theta};
      for (int k = 0; k < 3; ++k) {
        mn[k] = std::min(mn[k], v[k]);
        mx[k] = std::max(mx[k], v[k]);
      }
    };
    // dense grid, 41^3 points (corners included), plus the hip's own y line (ly = 0, where d1 is
    // smallest, by the analysis in joint_ranges_over), plus 20000 random points
    std::vector<double> ys;
    for (int j = 0; j < 41; ++j) ys.push_back(fv.y.min + fv.y.width() * j / 40.0);
    ys.push_back(hip_position(leg).y());
    for (int i = 0; i < 41; ++i)
      for (double y : ys)
        for (int k = 0; k < 41; ++k)
          take(Vec3(fv.x.min + fv.x.width() * i / 40.0, y, fv.z.min + fv.z.width() * k / 40.0));
    for (int n = 0; n < 20000; ++n)
      take(Vec3(fv.x.min + u(rng) * fv.x.width(), fv.y.min + u(rng) * fv.y.width(), fv.z.min + u(rng) * fv.z.width()));
    const Range* r[3] = {&L.d1, &L.d2, &L.theta};
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(mn[k], r[k]->min - 1e-12) << leg << " " << k;
      EXPECT_LE(mx[k], r[k]->max + 1e-12) << leg << " " << k;
      EXPECT_LT(mn[k] - r[k]->min, 1e-6) << leg << " " << k;
      EXPECT_LT(r[k]->max - mx[k], 1e-6) << leg << " " << k;
    }
  }
}

TEST(LegKinematics, DenseLineSearchFindsNoExtremeBeyondTheAnalysis) {
  // theta and d1 along every edge of the full box, sampled at 1e5 points: never beyond the limits.
  for (int leg : {1, 2, 5}) {
    const WorkingVolume fv = full_working_volume(leg);
    const JointLimits& L = joint_limits(leg);
    for (double x : {fv.x.min, fv.x.max})
      for (int e = 0; e < 4; ++e)
        for (int n = 0; n <= 100000; ++n) {
          const double t = n / 100000.0;
          Vec3 p;
          switch (e) {
            case 0:
              p = Vec3(x, fv.y.min + t * fv.y.width(), fv.z.min);
              break;
            case 1:
              p = Vec3(x, fv.y.min + t * fv.y.width(), fv.z.max);
              break;
            case 2:
              p = Vec3(x, fv.y.min, fv.z.min + t * fv.z.width());
              break;
            default:
              p = Vec3(x, fv.y.max, fv.z.min + t * fv.z.width());
              break;
          }
          ASSERT_TRUE(L.within(inverse_kinematics(leg, p), 1e-12)) << leg << " " << p.transpose();
        }
  }
}

TEST(LegKinematics, SolveLegFlags) {
  for (int leg = 1; leg <= 6; ++leg) {
    const WorkingVolume cwv = constrained_working_volume(leg);
    const WorkingVolume fv = full_working_volume(leg);
    const Vec3 c = cwv.center();
    LegSolution s = solve_leg(leg, c, cwv);
    EXPECT_FALSE(s.outside_cwv || s.beyond_limits || s.ik_domain_error);
    ASSERT_TRUE(s.link.has_value());
    // outside the constrained volume, inside the full one: a warning only
    for (const Vec3& p : {Vec3(cwv.x.max + 0.1, c.y(), c.z()), Vec3(c.x(), cwv.y.min - 0.17, c.z()),
                          Vec3(c.x(), c.y(), cwv.z.max + 0.15), Vec3(fv.x.min, fv.y.max, fv.z.max)}) {
      ASSERT_TRUE(fv.contains(p));
      s = solve_leg(leg, p, cwv);
      EXPECT_TRUE(s.outside_cwv) << leg << " " << p.transpose();
      EXPECT_FALSE(s.beyond_limits) << leg << " " << p.transpose();
      EXPECT_FALSE(s.ik_domain_error) << leg << " " << p.transpose();
    }
    // every corner of the full volume is within the limits
    for (const Vec3& p : grid(fv, 2)) EXPECT_FALSE(solve_leg(leg, p, cwv).beyond_limits) << p.transpose();
    // beyond the full volume in x: d2 leaves its range
    s = solve_leg(leg, Vec3(fv.x.max + 0.05, c.y(), c.z()), cwv);
    EXPECT_TRUE(s.beyond_limits);
    EXPECT_TRUE(s.outside_cwv);
    // deep inside the constrained volume: no warning, within limits, but the linkage is open
    s = solve_leg(leg, Vec3(c.x(), c.y(), -2.30), cwv);
    EXPECT_FALSE(s.outside_cwv);
    EXPECT_FALSE(s.beyond_limits);
    EXPECT_TRUE(s.ik_domain_error);
    EXPECT_FALSE(s.link.has_value());
  }
}

}  // namespace
}  // namespace asv
