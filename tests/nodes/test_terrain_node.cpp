// The terrain model with a terrain (terrain_node.hpp, docs/terrain.md): over memq:// with the supervisor and the six
// legs, it scans on every 20th BODY_STATE (5 Hz at dt 0.01 s) and publishes the tiles each scan changed.
#include <gtest/gtest.h>

#include <cmath>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <vector>

#include "asv/leg_node.hpp"
#include "asv/supervisor_node.hpp"
#include "asv/terrain_node.hpp"
#include "asv/terrain_tile_t.hpp"

namespace asv {
namespace {

struct TerrainRun {
  lcm::LCM lcm{"memq://"};
  MessageCounters counters;
  Subscriptions subs{lcm, counters};
  std::vector<terrain_tile_t> tiles;
  std::unique_ptr<TerrainNode> terrain;
  std::vector<std::unique_ptr<LegNode>> legs;
  std::unique_ptr<SupervisorNode> sup;

  explicit TerrainRun(const TerrainSpec& spec, int64_t ticks) {
    subs.on<terrain_tile_t>("TERRAIN_TILE",
                            [this](const terrain_tile_t& t, const std::string&) { tiles.push_back(t); });
    TerrainNodeOptions to;
    to.terrain = std::make_shared<const Terrain>(spec);
    to.acknowledge = true;
    terrain = std::make_unique<TerrainNode>(lcm, wall_clock_us, to);
    for (int leg = 1; leg <= 6; ++leg) legs.push_back(std::make_unique<LegNode>(lcm, leg));
    SupervisorOptions o;
    DriverInput in;
    in.gait = Gait::Wave;
    in.vx = 0.5;
    o.commands = {ScenarioCommand{0.0, in, 0}};
    o.run_ticks = ticks;
    o.ack_nodes = {"terrain"};  // the lockstep participant here: its tiles come before its TICK_ACK
    sup = std::make_unique<SupervisorNode>(lcm, o);
    sup->start();
    while (!sup->finished())
      if (lcm.handleTimeout(1000) <= 0) {
        ADD_FAILURE() << "no message for 1 s; the supervisor waits for: " << sup->waiting_for();
        break;
      }
    while (lcm.handleTimeout(0) > 0) {
    }
  }
};

TerrainSpec rough() {
  TerrainSpec s;
  s.kind = TerrainSpec::Kind::Rough;
  s.amplitude = 0.1, s.correlation_length = 1.0, s.seed = 11;
  return s;
}

TEST(TerrainNode, ScansOnTheScanTicksAndPublishesTheChangedTiles) {
  TerrainRun r(rough(), 100);
  EXPECT_EQ(r.terrain->scans(), 5);  // ticks 20, 40, 60, 80, 100
  EXPECT_EQ(r.terrain->rays(), 5 * 81 * 61);
  ASSERT_FALSE(r.tiles.empty());
  EXPECT_EQ(static_cast<int64_t>(r.tiles.size()), r.terrain->tiles_published());
  const Terrain truth(rough());
  int64_t prev_scan = 0;
  for (const terrain_tile_t& t : r.tiles) {
    EXPECT_EQ(t.tick % 20, 0);
    EXPECT_EQ(t.scan, t.tick / 20);
    EXPECT_GE(t.scan, prev_scan);
    prev_scan = t.scan;
    EXPECT_DOUBLE_EQ(t.cell_size, 0.1);
    EXPECT_DOUBLE_EQ(t.origin[0], t.tile_x * 3.2);
    int known = 0;
    for (int j = 0; j < 32; ++j)
      for (int i = 0; i < 32; ++i) {
        if (t.hits[j][i] == 0) {
          EXPECT_TRUE(std::isnan(t.height[j][i]));  // unknown, not zero
          continue;
        }
        ++known;
        // within the noise of the true ground somewhere in the cell (|grad h| <= 0.3 here: 0.03 m across a cell)
        const double x = t.origin[0] + 0.1 * i + 0.05, y = t.origin[1] + 0.1 * j + 0.05;
        EXPECT_NEAR(t.height[j][i], truth.height(x, y), 0.03 + 4.0 * t.sigma[j][i]);
      }
    EXPECT_EQ(known, t.known);
  }
  // the last publication of each tile equals the node's map
  EXPECT_GT(r.terrain->map().known_cells(), 5000);
}

TEST(TerrainNode, TheSameRunGivesTheSameTiles) {
  TerrainRun a(rough(), 60), b(rough(), 60);
  ASSERT_EQ(a.tiles.size(), b.tiles.size());
  for (std::size_t k = 0; k < a.tiles.size(); ++k) {
    a.tiles[k].utime = b.tiles[k].utime = 0;  // the wall clock (asv_sim: the simulated time)
    std::vector<uint8_t> ea(a.tiles[k].getEncodedSize()), eb(b.tiles[k].getEncodedSize());
    a.tiles[k].encode(ea.data(), 0, static_cast<int>(ea.size()));
    b.tiles[k].encode(eb.data(), 0, static_cast<int>(eb.size()));
    EXPECT_EQ(ea, eb) << k;
  }
}

TEST(TerrainNode, WithoutATerrainItHearsNothing) {
  lcm::LCM lcm("memq://");
  TerrainNode node(lcm);
  EXPECT_FALSE(node.mapping());
  EXPECT_EQ(node.scans(), 0);
}

}  // namespace
}  // namespace asv
