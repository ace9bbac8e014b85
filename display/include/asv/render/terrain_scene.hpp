// What the display knows of the ground (docs/display.md "Terrain"): the true terrain of the run's scenario
// (--scenario: the scenario key "terrain", parsed by the scenario loader, heights from core's Terrain), the
// controller's elevation map as the legs hold it (TERRAIN_TILE: a tile replaces the copy of that tile), the latest
// foothold search of each leg (FOOTHOLD_PROBE) and the rangefinder's latest scan. No channel carries the scan's rays:
// they are cast again here by core's Rangefinder from the BODY_STATE pose of the scan tick (the terrain model scans on
// BODY_STATE k when k is a multiple of the scan interval), with the scenario's seed, so they are the terrain model's
// rays, noise included. Fed by the same calls live and from a log.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <utility>

#include "asv/body_state_t.hpp"
#include "asv/foothold_probe_t.hpp"
#include "asv/rangefinder.hpp"
#include "asv/terrain.hpp"
#include "asv/terrain_tile_t.hpp"

namespace asv::render {

class TerrainScene {
 public:
  TerrainScene() = default;
  // The true terrain and its rangefinder (the scenario's "terrain"); without them the ground is the level board.
  TerrainScene(std::shared_ptr<const Terrain> truth, RangefinderConfig rangefinder);

  const Terrain* truth() const { return truth_.get(); }
  // The ground's height under earth (x, y): the true terrain's, else 0 (the level board) [m].
  double ground(double x, double y) const { return truth_ ? truth_->height(x, y) : 0.0; }

  // BODY_STATE of every tick, in order: a tick that does not grow starts a new run (map, probes and scan cleared);
  // the pose of a scan tick is kept for the scan.
  void body(const body_state_t& b);
  // A TERRAIN_TILE; false (refused, not kept) unless its cell size is 0.1 m, its origin finite and its origin the
  // corner of its tile index.
  bool tile(const terrain_tile_t& t);
  // A FOOTHOLD_PROBE; false for a leg outside 1..6 or non-finite points.
  bool probe(const foothold_probe_t& p);

  using Key = std::pair<int32_t, int32_t>;
  struct HeldTile {
    terrain_tile_t tile;
    uint64_t version = 0;  // map_version() when it came
  };
  const std::map<Key, HeldTile>& tiles() const { return tiles_; }
  // Increases with every tile kept (a renderer rebuilds what it drew of the map when it changes).
  uint64_t map_version() const { return map_version_; }
  // The lowest and highest known height of the map [m] (lo > hi: no known cell).
  double map_lo() const { return map_lo_; }
  double map_hi() const { return map_hi_; }
  const std::optional<foothold_probe_t>& latest_probe(int leg) const { return probes_[size_t(leg - 1)]; }
  // The latest scan (cast on first use and kept until the next scan tick); nullptr without a true terrain or before
  // the first scan tick.
  const RangeScan* scan() const;
  int64_t scan_tick() const { return scan_body_ ? scan_body_->tick : -1; }
  const RangefinderConfig* rangefinder_config() const { return rangefinder_ ? &rangefinder_->config() : nullptr; }

 private:
  std::shared_ptr<const Terrain> truth_;
  std::optional<Rangefinder> rangefinder_;
  std::map<Key, HeldTile> tiles_;
  uint64_t map_version_ = 0;
  double map_lo_ = 1.0, map_hi_ = -1.0;
  std::array<std::optional<foothold_probe_t>, 6> probes_{};
  int64_t last_tick_ = -1;
  std::optional<body_state_t> scan_body_;
  mutable std::optional<RangeScan> scan_;
};

// The true terrain and rangefinder of a scenario file (load_scenario); a scenario without "terrain" gives the level
// board. Throws asv::ScenarioError naming the file.
TerrainScene terrain_scene_from_scenario(const std::string& path);

}  // namespace asv::render
