// The energy stability margin (energy_stability.hpp) on worked cases.
#include <gtest/gtest.h>

#include <cmath>

#include "asv/energy_stability.hpp"

namespace asv {
namespace {

TEST(EnergyStability, LevelSquareWorkedCase) {
  // feet at (+-1, +-1, 0), the CG 1.6 m above the centre: every edge 1 m away, R = sqrt(1 + 1.6^2) = 1.8868 m, so
  // the CG rises by R - 1.6 = 0.2868 m to tip over any edge
  const std::vector<Vec3> feet = {Vec3(1, 1, 0), Vec3(-1, 1, 0), Vec3(-1, -1, 0), Vec3(1, -1, 0)};
  const double n = normalized_energy_stability_margin(Vec3(0, 0, 1.6), feet);
  EXPECT_NEAR(n, std::sqrt(1.0 + 1.6 * 1.6) - 1.6, 1e-12);
  EXPECT_NEAR(energy_stability_margin(Vec3(0, 0, 1.6), feet), 2700.0 * 9.80665 * n, 1e-9);
  // off centre by 0.4 m toward +x: the +x edge is 0.6 m away
  EXPECT_NEAR(normalized_energy_stability_margin(Vec3(0.4, 0, 1.6), feet), std::sqrt(0.36 + 2.56) - 1.6, 1e-12);
  // outside: negative
  EXPECT_LT(normalized_energy_stability_margin(Vec3(1.2, 0, 1.6), feet), 0.0);
  EXPECT_EQ(normalized_energy_stability_margin(Vec3(0, 0, 1.6), {Vec3(0, 0, 0), Vec3(1, 0, 0)}), 0.0);
}

TEST(EnergyStability, OnASlopeTheDownhillEdgeIsTheWeakOne) {
  // the square on a plane rising by tan(a) along +x, the CG 1.6 m above its centre along the plane's normal: the
  // static (projected) margin sees the CG's projection moved downhill by 1.6 sin(a); the energy margin is the
  // downhill edge's: axis along y at x = -cos(a), z = -sin(a); R from the CG there
  const double a = 10.0 * 3.14159265358979323846 / 180.0;
  const double c = std::cos(a), s = std::sin(a);
  auto on = [&](double u, double y) { return Vec3(u * c, y, u * s); };  // u along the slope
  const std::vector<Vec3> feet = {on(1, 1), on(-1, 1), on(-1, -1), on(1, -1)};
  const Vec3 cg = Vec3(-1.6 * s, 0.0, 1.6 * c);
  const Vec3 down = on(-1, 0);
  const double r = std::hypot(cg.x() - down.x(), cg.z() - down.z());
  const double expected = down.z() + r - cg.z();
  EXPECT_NEAR(normalized_energy_stability_margin(cg, feet), expected, 1e-12);
  // less than on level ground with the same geometry
  EXPECT_LT(expected, std::sqrt(1.0 + 1.6 * 1.6) - 1.6);
}

}  // namespace
}  // namespace asv
