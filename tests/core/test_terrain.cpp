// The true terrain (core/terrain.hpp, docs/terrain.md): heights, normals and the ray cast of every kind.
#include <gtest/gtest.h>

#include <cmath>

#include "asv/terrain.hpp"

namespace asv {
namespace {

constexpr double kPi = 3.14159265358979323846;

TerrainSpec slope(double pitch, double roll) {
  TerrainSpec s;
  s.kind = TerrainSpec::Kind::Slope;
  s.pitch = pitch, s.roll = roll;
  return s;
}
TerrainSpec steps(double height, double spacing, double start, int count) {
  TerrainSpec s;
  s.kind = TerrainSpec::Kind::Steps;
  s.height = height, s.spacing = spacing, s.start = start, s.count = count;
  return s;
}
TerrainSpec rough(double amplitude, double length, uint64_t seed) {
  TerrainSpec s;
  s.kind = TerrainSpec::Kind::Rough;
  s.amplitude = amplitude, s.correlation_length = length, s.seed = seed;
  return s;
}

TEST(Terrain, SlopeRisesByTheTangentsThroughTheOrigin) {
  const Terrain t(slope(10.0 * kPi / 180.0, -5.0 * kPi / 180.0));
  EXPECT_DOUBLE_EQ(t.height(0.0, 0.0), 0.0);
  EXPECT_NEAR(t.height(1.0, 0.0), std::tan(10.0 * kPi / 180.0), 1e-15);
  EXPECT_NEAR(t.height(0.0, 2.0), 2.0 * std::tan(-5.0 * kPi / 180.0), 1e-15);
  const Vec3 n = t.normal(3.0, 4.0);
  EXPECT_NEAR(n.norm(), 1.0, 1e-15);
  // the normal is perpendicular to both directions along the ground
  EXPECT_NEAR(n.dot(Vec3(1.0, 0.0, std::tan(10.0 * kPi / 180.0))), 0.0, 1e-15);
  EXPECT_NEAR(n.dot(Vec3(0.0, 1.0, std::tan(-5.0 * kPi / 180.0))), 0.0, 1e-15);
}

TEST(Terrain, StepsRiseAlongXFromStart) {
  const Terrain up(steps(0.2, 0.5, 3.0, 3));
  EXPECT_EQ(up.height(2.999, 7.0), 0.0);
  EXPECT_DOUBLE_EQ(up.height(3.0, 0.0), 0.2);  // a riser belongs to the tread beyond it
  EXPECT_DOUBLE_EQ(up.height(3.49, 0.0), 0.2);
  EXPECT_DOUBLE_EQ(up.height(3.5, 0.0), 0.4);
  EXPECT_NEAR(up.height(10.0, 0.0), 0.6, 1e-15);  // three risers, then level
  const Terrain down(steps(-0.2, 0.5, 3.0, 0));
  EXPECT_NEAR(down.height(5.25, 0.0), -1.0, 1e-15);  // without end
  EXPECT_EQ(up.normal(3.2, 0.0), Vec3::UnitZ());
}

TEST(Terrain, DitchesAreTrenchesAcrossX) {
  TerrainSpec s;
  s.kind = TerrainSpec::Kind::Ditches;
  s.width = 0.4, s.depth = 0.3, s.spacing = 2.0, s.start = 3.0, s.count = 2;
  const Terrain t(s);
  EXPECT_EQ(t.height(2.9, 0.0), 0.0);
  EXPECT_EQ(t.height(3.1, 5.0), -0.3);
  EXPECT_EQ(t.height(3.5, 0.0), 0.0);
  EXPECT_EQ(t.height(5.2, 0.0), -0.3);
  EXPECT_EQ(t.height(7.2, 0.0), 0.0);  // only two
}

TEST(Terrain, RoughIsBoundedSmoothAndSeeded) {
  const Terrain a(rough(0.1, 1.0, 7)), b(rough(0.1, 1.0, 7)), c(rough(0.1, 1.0, 8));
  double lo = 1.0, hi = -1.0;
  int differ = 0;
  for (int i = 0; i < 2000; ++i) {
    const double x = -20.0 + 0.0271 * i, y = 13.0 - 0.0173 * i;
    const double h = a.height(x, y);
    lo = std::min(lo, h), hi = std::max(hi, h);
    EXPECT_EQ(h, b.height(x, y));
    differ += h != c.height(x, y);
    // the analytic normal agrees with finite differences
    const double e = 1e-6;
    const double hx = (a.height(x + e, y) - a.height(x - e, y)) / (2 * e);
    const double hy = (a.height(x, y + e) - a.height(x, y - e)) / (2 * e);
    const Vec3 n = a.normal(x, y);
    EXPECT_NEAR(-n.x() / n.z(), hx, 1e-6);
    EXPECT_NEAR(-n.y() / n.z(), hy, 1e-6);
  }
  EXPECT_GE(lo, -0.1);
  EXPECT_LE(hi, 0.1);
  EXPECT_GT(hi - lo, 0.08);  // it is rough
  EXPECT_GT(differ, 1990);   // another seed, another ground
}

TEST(Terrain, HeightfieldIsBilinearAndClampedAtItsEdges) {
  auto g = std::make_shared<HeightGrid>();
  g->nx = 3, g->ny = 2, g->resolution = 0.1, g->origin_x = 1.0, g->origin_y = 2.0;
  g->heights = {0.0f, 1.0f, 2.0f, 1.0f, 2.0f, 3.0f};
  TerrainSpec s;
  s.kind = TerrainSpec::Kind::Heightfield;
  s.grid = g;
  const Terrain t(s);
  EXPECT_NEAR(t.height(1.1, 2.0), 1.0, 1e-6);
  EXPECT_NEAR(t.height(1.05, 2.05), 1.0, 1e-6);
  EXPECT_NEAR(t.height(1.2, 2.1), 3.0, 1e-6);
  EXPECT_NEAR(t.height(-5.0, -5.0), 0.0, 1e-6);  // outside: the nearest edge
  EXPECT_NEAR(t.height(9.0, 9.0), 3.0, 1e-6);
  EXPECT_DOUBLE_EQ(t.min_height(), 0.0);
  EXPECT_DOUBLE_EQ(t.max_height(), 3.0);
}

TEST(TerrainCast, PlaneHitIsExact) {
  const double p = 8.0 * kPi / 180.0, r = 3.0 * kPi / 180.0;
  const Terrain t(slope(p, r));
  const Vec3 o(1.0, -2.0, 3.0);
  const Vec3 d = Vec3(0.8, 0.3, -0.6).normalized();
  const auto hit = t.cast(o, d, 20.0);
  ASSERT_TRUE(hit);
  // o.z + s d.z = tan p (o.x + s d.x) + tan r (o.y + s d.y)
  const double s =
      (o.z() - std::tan(p) * o.x() - std::tan(r) * o.y()) / (std::tan(p) * d.x() + std::tan(r) * d.y() - d.z());
  EXPECT_NEAR(hit->range, s, 1e-12);
  EXPECT_NEAR(hit->point.z(), t.height(hit->point.x(), hit->point.y()), 1e-12);
  EXPECT_FALSE(t.cast(o, d, s - 1e-6));                  // out of range
  EXPECT_FALSE(t.cast(o, Vec3(0.0, 0.0, 1.0), 100.0));   // upwards
  EXPECT_FALSE(t.cast(Vec3(0.0, 0.0, -1.0), d, 100.0));  // from below the ground
}

TEST(TerrainCast, StepTreadAndRiserAreExact) {
  const Terrain t(steps(0.2, 0.5, 3.0, 1));  // one step of 0.2 m at x = 3
  // steep: over the riser onto the top
  const double dep = 20.0 * kPi / 180.0;
  const Vec3 o(0.0, 0.0, 2.5);
  const Vec3 d(std::cos(dep), 0.0, -std::sin(dep));
  auto hit = t.cast(o, d, 20.0);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->point.z(), 0.2, 1e-12);
  EXPECT_NEAR(hit->point.x(), 2.3 / std::tan(dep), 1e-12);
  // shallow, low: into the riser's wall at x = 3
  const Vec3 o2(0.0, 1.0, 0.1);
  const Vec3 d2 = Vec3(1.0, 0.0, -0.01).normalized();
  hit = t.cast(o2, d2, 20.0);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->point.x(), 3.0, 1e-12);
  EXPECT_NEAR(hit->point.z(), 0.07, 1e-12);
  EXPECT_NEAR(hit->range, 3.0 / d2.x(), 1e-12);
  // before the riser: the lower tread
  const Vec3 d3 = Vec3(1.0, 0.0, -0.1).normalized();
  hit = t.cast(o2, d3, 20.0);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->point.x(), 1.0, 1e-12);
  EXPECT_NEAR(hit->point.z(), 0.0, 1e-12);
}

TEST(TerrainCast, DownStepFarSideIsTheLowerTread) {
  const Terrain down(steps(-0.5, 0.5, 3.0, 1));
  // from z = 1 at 45 deg: reaches z = 0 at x = 1 (before the edge)
  auto hit = down.cast(Vec3(0.0, 0.0, 1.0), Vec3(1.0, 0.0, -1.0).normalized(), 20.0);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->point.x(), 1.0, 1e-12);
  // from z = 2 at a shallow angle over the edge: the lower tread, z = -0.5
  const Vec3 d = Vec3(1.0, 0.0, -0.5).normalized();
  hit = down.cast(Vec3(0.0, 0.0, 2.0), d, 20.0);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->point.z(), -0.5, 1e-12);
  EXPECT_NEAR(hit->point.x(), 5.0, 1e-12);
}

TEST(TerrainCast, MarchFindsTheFirstCrossingWithinTheTolerance) {
  const Terrain t(rough(0.15, 0.8, 3));
  for (int k = 0; k < 200; ++k) {
    const double az = -0.7 + 0.007 * k, dep = 0.26 + 0.005 * k;
    const Vec3 o(0.3 * k, -0.1 * k, 2.6);
    const Vec3 d(std::cos(dep) * std::cos(az), std::cos(dep) * std::sin(az), -std::sin(dep));
    const auto hit = t.cast(o, d, 10.0);
    ASSERT_TRUE(hit) << k;
    const Vec3 p = hit->point;
    EXPECT_NEAR(p.z(), t.height(p.x(), p.y()), 1e-5) << k;
    // no earlier crossing: the ray is above the ground before the hit
    for (double s = 0.0; s < hit->range - 1e-4; s += 0.005) {
      const Vec3 q = o + s * d;
      ASSERT_GT(q.z(), t.height(q.x(), q.y())) << k << " s " << s;
    }
  }
}

TEST(NormalStream, IsDeterministicWithUnitVariance) {
  NormalStream a(42), b(42);
  double sum = 0.0, sq = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double v = a.next();
    EXPECT_EQ(v, b.next());
    sum += v, sq += v * v;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.03);
  EXPECT_NEAR(sq / n, 1.0, 0.03);
}

}  // namespace
}  // namespace asv
