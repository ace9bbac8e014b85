// The cab's rangefinder (core/rangefinder.hpp) and the elevation map built from it (core/elevation_map.hpp).
#include <gtest/gtest.h>

#include <cmath>

#include "asv/elevation_map.hpp"
#include "asv/rangefinder.hpp"

namespace asv {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

RangefinderConfig noiseless() {
  RangefinderConfig c;
  c.range_sigma = 0.0;
  return c;
}

TerrainSpec one_step(double height, double x) {
  TerrainSpec s;
  s.kind = TerrainSpec::Kind::Steps;
  s.height = height, s.spacing = 1.0, s.start = x, s.count = 1;
  return s;
}

TEST(Rangefinder, OnLevelGroundEveryRayHitsAtTheAnalyticRange) {
  const Rangefinder rf(noiseless());
  const Terrain level{TerrainSpec{}};
  const RangeScan s = rf.scan(Pose{}, level, 10);
  ASSERT_EQ(s.rays.size(), 81u * 61u);
  // the aperture 0.98 m above the body centre at H0 = 1.6 m, 3.22 m ahead
  EXPECT_NEAR(s.origin.x(), 3.22, 1e-12);
  EXPECT_NEAR(s.origin.z(), 2.58, 1e-12);
  EXPECT_EQ(s.hits, 81 * 61);  // 2.58 / sin 15 deg = 9.97 m < 10 m: every ray
  for (const RangeReturn& r : s.rays) {
    ASSERT_TRUE(r.hit);
    EXPECT_NEAR(r.range, 2.58 / std::sin(r.depression), 1e-12);
    EXPECT_NEAR(r.point.z(), 0.0, 1e-12);
  }
  // the field of view: 40 deg each side, 15..75 deg below
  EXPECT_NEAR(s.rays.front().azimuth, 40 * kDeg, 1e-12);
  EXPECT_NEAR(s.rays.back().azimuth, -40 * kDeg, 1e-12);
  EXPECT_NEAR(s.rays.front().depression, 15 * kDeg, 1e-12);
  EXPECT_NEAR(s.rays.back().depression, 75 * kDeg, 1e-12);
}

TEST(Rangefinder, RaysTurnWithTheBody) {
  const Rangefinder rf(noiseless());
  const Terrain level{TerrainSpec{}};
  Pose p;
  p.position = Vec3(5.0, -2.0, 1.4);
  p.yaw = 0.5, p.pitch = 0.1;  // nose down: the rays reach the ground sooner
  const RangeScan s = rf.scan(p, level, 3);
  for (const RangeReturn& r : s.rays) {
    if (!r.hit) continue;
    EXPECT_NEAR(r.point.z(), 0.0, 1e-12);
    EXPECT_NEAR((r.point - s.origin).norm(), r.range, 1e-12);
  }
  EXPECT_GT(s.hits, 81 * 60);
}

TEST(Rangefinder, OnAStepItSeesTheRiserAndBothTreads) {
  const Rangefinder rf(noiseless());
  const Terrain step(one_step(0.3, 6.0));
  const RangeScan s = rf.scan(Pose{}, step, 1);
  int low = 0, top = 0, wall = 0;
  for (const RangeReturn& r : s.rays) {
    ASSERT_TRUE(r.hit);
    const auto exact = step.cast(s.origin, r.direction, 10.0);
    ASSERT_TRUE(exact);
    EXPECT_EQ(r.range, exact->range);
    const Vec3 p = r.point;
    if (std::abs(p.z()) < 1e-12 && p.x() < 6.0)
      ++low;
    else if (std::abs(p.z() - 0.3) < 1e-12 && p.x() >= 6.0)
      ++top;
    else if (std::abs(p.x() - 6.0) < 1e-9 && p.z() > 0.0 && p.z() < 0.3)
      ++wall;
    else
      ADD_FAILURE() << "a hit off the step: " << p.transpose();
  }
  EXPECT_GT(low, 0);
  EXPECT_GT(top, 0);
  EXPECT_GT(wall, 0);  // the riser faces the scanner
  EXPECT_EQ(low + top + wall, s.hits);
}

TEST(Rangefinder, NoiseIsSeededByTickWithTheStatedSigma) {
  RangefinderConfig c;
  c.range_sigma = 0.02;
  c.seed = 5;
  const Rangefinder rf(c);
  const Terrain level{TerrainSpec{}};
  const RangeScan a = rf.scan(Pose{}, level, 20), b = rf.scan(Pose{}, level, 20), d = rf.scan(Pose{}, level, 40);
  double sum = 0.0, sq = 0.0;
  int same = 0;
  for (std::size_t i = 0; i < a.rays.size(); ++i) {
    EXPECT_EQ(a.rays[i].range, b.rays[i].range);
    same += a.rays[i].range == d.rays[i].range;
    const double e = a.rays[i].range - a.rays[i].true_range;
    sum += e, sq += e * e;
  }
  const double n = static_cast<double>(a.rays.size());
  EXPECT_EQ(same, 0);
  EXPECT_NEAR(sum / n, 0.0, 0.002);
  EXPECT_NEAR(std::sqrt(sq / n), 0.02, 0.001);
  EXPECT_EQ(rf.every(0.01), 20);  // 5 Hz at 100 Hz ticks
  EXPECT_EQ(rf.every(0.5), 1);
}

// A known course scanned from a walk along x: the map equals the course where it was seen, is unknown elsewhere.
TEST(ElevationMap, ScansOfAKnownCourseGiveTheCourseWhereSeenAndUnknownElsewhere) {
  RangefinderConfig c;
  c.range_sigma = 0.02;
  const Rangefinder rf(c);
  const Terrain course(one_step(0.2, 8.0));
  ElevationMap map;
  for (int k = 0; k < 20; ++k) {
    Pose p;
    p.position = Vec3(0.1 * k, 0.0, 1.6);
    map.fuse(rf.scan(p, course, k + 1), c.range_sigma);
  }
  ASSERT_GT(map.known_cells(), 3000);
  int checked = 0, within = 0;
  double worst = 0.0;
  for (const auto& [key, tile] : map.tiles()) {
    const auto o = map.tile_origin(key);
    for (int j = 0; j < 32; ++j)
      for (int i = 0; i < 32; ++i) {
        const MapCell& cell = tile.cells[j * 32 + i];
        if (cell.hits == 0) continue;
        const double x0 = o.first + i * 0.1, y0 = o.second + j * 0.1;
        // the cells either side of the riser: hits of both treads and of the wall (the noise moves a hit along its
        // ray, by up to 4 sigma = 0.08 m)
        if (std::abs(x0 + 0.05 - 8.0) < 0.12) continue;
        const double truth = course.height(x0 + 0.05, y0 + 0.05);
        const double err = std::abs(cell.height - truth);
        worst = std::max(worst, err);
        ++checked;
        within += err <= 4.0 * std::sqrt(cell.variance);
      }
  }
  EXPECT_GT(checked, 3000);
  EXPECT_GE(within, 0.999 * checked);  // within 4 sigma of the fused estimate
  EXPECT_LT(worst, 0.08);              // never worse than 4 sigma of one range
  // never seen: behind the scanner, beyond its range, outside its field of view
  EXPECT_FALSE(map.cell_at(-1.0, 0.0));
  EXPECT_FALSE(map.cell_at(1.0, 0.0));  // under the cab (nearest ground 0.7 m ahead of the aperture)
  EXPECT_FALSE(map.cell_at(20.0, 0.0));
  EXPECT_FALSE(map.cell_at(5.0, 8.0));
  ASSERT_TRUE(map.cell_at(6.0, 0.0));
  EXPECT_NEAR(map.cell_at(6.0, 0.0)->height, 0.0, 0.03);
  ASSERT_TRUE(map.cell_at(9.5, 0.0));
  EXPECT_NEAR(map.cell_at(9.5, 0.0)->height, 0.2, 0.03);
}

TEST(ElevationMap, FusionIsTheInverseVarianceMeanAndDeterministic) {
  RangeScan s;
  RangeReturn r;
  r.hit = true;
  r.direction = Vec3(0.0, 0.0, -1.0);
  for (double z : {0.10, 0.12, 0.14}) {
    r.point = Vec3(0.25, 0.35, z);
    s.rays.push_back(r);
  }
  ElevationMap a, b;
  const auto changed = a.fuse(s, 0.02);
  b.fuse(s, 0.02);
  ASSERT_EQ(changed.size(), 1u);
  const auto cell = a.cell_at(0.21, 0.39);
  ASSERT_TRUE(cell);
  EXPECT_EQ(cell->hits, 3);
  EXPECT_NEAR(cell->height, 0.12, 1e-12);  // equal variances: the mean
  const double m = 0.02 * 0.02 + 0.005 * 0.005;
  EXPECT_NEAR(cell->variance, m / 3.0, 1e-15);
  EXPECT_EQ(b.cell_at(0.21, 0.39)->height, cell->height);
  EXPECT_FALSE(a.cell_at(0.31, 0.39));  // the neighbour: unknown, not zero
  // around the vehicle: far tiles are forgotten
  EXPECT_EQ(a.forget_far(100.0, 0.0), 1);
  EXPECT_FALSE(a.cell_at(0.21, 0.39));
}

}  // namespace
}  // namespace asv
