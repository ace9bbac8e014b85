// The kinematic plant on the true terrain (vehicle_model.hpp with VehicleConfig::terrain, docs/terrain.md): a foot
// is in contact where it reaches the ground, and its clearance is its height above the ground under it.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "asv/body_motion.hpp"
#include "asv/vehicle_model.hpp"

namespace asv {
namespace {

TEST(VehicleOnTerrain, ContactAndClearanceFollowTheTrueGround) {
  TerrainSpec step;
  step.kind = TerrainSpec::Kind::Steps;
  step.height = 0.2, step.spacing = 1.0, step.start = 1.0, step.count = 1;  // under the front feet (x = 1.81)
  VehicleConfig cfg;
  cfg.terrain = std::make_shared<const Terrain>(step);
  VehicleModel model(cfg);
  VehicleModel level;                         // no terrain: z = 0
  PerLeg<std::optional<JointValues>> held{};  // every actuator holds init.c's stance (every foot at z = 0)
  const VehicleSnapshot s = model.step(Pose{}, held), l = level.step(Pose{}, held);
  for (int i = 0; i < kNumLegs; ++i) {
    EXPECT_NEAR(s.foot_earth[i].z(), 0.0, 1e-9);
    const bool front = i < 2;  // legs 1, 2 stand on the step's top: their feet are 0.2 m inside it
    EXPECT_NEAR(s.ground[i], front ? 0.2 : 0.0, 1e-12) << i;
    EXPECT_NEAR(s.clearance[i], front ? -0.2 : 0.0, 1e-9) << i;
    EXPECT_TRUE(s.contact[i]);
    EXPECT_EQ(l.contact[i], s.contact[i]);
    EXPECT_NEAR(l.clearance[i], 0.0, 1e-9);
  }
  // the body 0.15 m higher: the rear and middle feet hang over the level ground, the front ones are still inside
  Pose up;
  up.position.z() += 0.15;
  const VehicleSnapshot h = model.step(up, held);
  for (int i = 0; i < kNumLegs; ++i) {
    EXPECT_NEAR(h.clearance[i], i < 2 ? -0.05 : 0.15, 1e-9) << i;
    EXPECT_EQ(h.contact[i], i < 2) << i;
  }
}

TEST(VehicleOnTerrain, OnASlopeTheUphillFeetAreBelowAndTheDownhillFeetAbove) {
  TerrainSpec slope;
  slope.kind = TerrainSpec::Kind::Slope;
  slope.pitch = 0.1;  // rises along +x
  VehicleConfig cfg;
  cfg.terrain = std::make_shared<const Terrain>(slope);
  VehicleModel model(cfg);
  const VehicleSnapshot s = model.step(Pose{}, {});
  for (int i = 0; i < kNumLegs; ++i) {
    const double x = s.foot_earth[i].x();
    EXPECT_NEAR(s.clearance[i], -std::tan(0.1) * x, 1e-9);
    EXPECT_EQ(s.contact[i], x >= -1e-3 / std::tan(0.1)) << i;  // the feet behind x = 0 hang above the ground
  }
}

}  // namespace
}  // namespace asv
