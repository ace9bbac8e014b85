// The true terrain in the physical plant (vehicle/mujoco_terrain.hpp, docs/terrain.md): the model's ground becomes a
// height field of the same Terrain, one foot radius below it (on a height field the feet are 1 cm spheres:
// vehicle/src/mujoco_terrain.cpp), as the level plane lies below z = 0.
#include <gtest/gtest.h>

#include <cmath>

#include "asv/mujoco_plant.hpp"
#include "asv/mujoco_terrain.hpp"

namespace asv {
namespace {

void expect_ground(const TerrainSpec& spec, double tolerance) {
  const Terrain t(spec);
  std::string err;
  mjModel_* m = load_model_on_terrain(default_plant_model(), t, {}, &err);
  ASSERT_TRUE(m) << err;
  std::vector<std::pair<double, double>> xy;
  for (int k = 0; k < 40; ++k) xy.emplace_back(-5.0 + 0.73 * k + 0.05, -9.0 + 0.41 * k + 0.05);
  const std::vector<double> z = model_ground_heights(m, xy);
  for (std::size_t k = 0; k < xy.size(); ++k)
    EXPECT_NEAR(z[k], t.height(xy[k].first, xy[k].second) - 0.01, tolerance) << xy[k].first << ", " << xy[k].second;
  free_model(m);
}

TEST(MujocoTerrain, TheHeightFieldCarriesTheSlope) {
  TerrainSpec s;
  s.kind = TerrainSpec::Kind::Slope;
  s.pitch = 0.17, s.roll = -0.05;
  expect_ground(s, 1e-4);  // a plane: bilinear is exact, float samples
}

TEST(MujocoTerrain, TheHeightFieldCarriesRoughGround) {
  TerrainSpec s;
  s.kind = TerrainSpec::Kind::Rough;
  s.amplitude = 0.1, s.correlation_length = 1.5, s.seed = 2;
  expect_ground(s, 2e-3);  // sampled at 0.1 m
}

TEST(MujocoTerrain, ThePlantLoadsAndStandsOnTheTerrain) {
  TerrainSpec s;
  s.kind = TerrainSpec::Kind::Rough;
  s.amplitude = 0.02, s.correlation_length = 2.0, s.seed = 1;
  MujocoPlantConfig c;
  c.terrain = std::make_shared<const Terrain>(s);
  MujocoPlant plant(c);
  EXPECT_GT(plant.total_mass(), 1000.0);
}

}  // namespace
}  // namespace asv
