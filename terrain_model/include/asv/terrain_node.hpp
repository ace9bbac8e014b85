// The terrain model: serves the ground the vehicle walks on. TERRAIN: the plane z = 0 with the thesis's
// green-and-white checkerboard of 1 m squares (as before, with or without a terrain). With a scenario "terrain"
// (docs/terrain.md) it also runs the cab's rangefinder against the true terrain on the BODY_STATE pose of every
// scan tick, fuses the returns into the elevation map and publishes the tiles each scan changed on TERRAIN_TILE —
// before TICK_ACK of that tick, so that the map of tick k is out before LEG_COMMAND k+1 (lockstep).
#pragma once

#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <string>

#include "asv/body_state_t.hpp"
#include "asv/elevation_map.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/rangefinder.hpp"
#include "asv/terrain.hpp"
#include "asv/terrain_t.hpp"
#include "asv/terrain_tile_t.hpp"

namespace asv {

terrain_t level_checkerboard(int64_t seq, int64_t utime);

struct TerrainNodeOptions {
  std::shared_ptr<const Terrain> terrain;  // the true terrain; nullptr: no rangefinder, no map (level ground)
  RangefinderConfig rangefinder;
  ElevationMapConfig map;
  bool acknowledge = false;      // a lockstep participant: TICK_ACK k after the tiles of tick k (./asv up --lockstep)
  std::string name = "terrain";  // its TICK_ACK node name
};

// TERRAIN_TILE message of one tile of the map.
terrain_tile_t make_terrain_tile(const ElevationMap& map, const ElevationMap::Key& key, int64_t tick, double t,
                                 int64_t scan, int64_t utime);

class TerrainNode {
 public:
  using Clock = std::function<int64_t()>;
  explicit TerrainNode(TransportRef transport, Clock clock = wall_clock_us, TerrainNodeOptions options = {});
  void publish_now();  // publish TERRAIN once
  // Publishes at `period_us` of wall clock; call from the process's loop.
  void poll(int64_t now_us, int64_t period_us = 1000000);

  bool mapping() const { return opt_.terrain != nullptr; }
  const ElevationMap& map() const { return map_; }
  int64_t scans() const { return scans_; }
  int64_t tiles_published() const { return tiles_published_; }
  int64_t last_tick() const { return last_tick_; }
  int64_t rays() const { return rays_; }
  int64_t hits() const { return hits_; }
  const MessageCounters& counters() const { return counters_; }
  std::string summary() const;  // one line: scans, hits, known cells

 private:
  void on_body(const body_state_t& b);

  TransportRef lcm_;  // the transport (transport.hpp)
  Clock clock_;
  TerrainNodeOptions opt_;
  MessageCounters counters_;
  std::unique_ptr<Subscriptions> subs_;  // only with a terrain
  Rangefinder rangefinder_;
  ElevationMap map_;
  int64_t seq_ = 0;
  int64_t last_us_ = 0;
  int64_t last_tick_ = 0, scans_ = 0, tiles_published_ = 0, rays_ = 0, hits_ = 0;
};

}  // namespace asv
