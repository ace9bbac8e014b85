// The controller's elevation map (docs/terrain.md "The elevation map"): built only from what the rangefinder sees.
// An earth-aligned grid of square cells (cell (i, j) covers x in [i·cell, (i+1)·cell), y likewise), held in tiles
// of tile_cells x tile_cells around the vehicle. Each cell: the fused height, its variance and the number of hits;
// a cell without hits is unknown (never zero). Fusion: every hit is a measurement of its cell's height with the
// variance (range_sigma·|direction z|)² + sigma_floor², fused by a scalar Kalman update (the inverse-variance
// weighted mean of the hits). Pure.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <utility>
#include <vector>

#include "asv/rangefinder.hpp"
#include "asv/types.hpp"

namespace asv {

struct ElevationMapConfig {
  double cell = 0.1;           // cell edge [m]
  int tile_cells = 32;         // a tile's cells per side (terrain_tile_t's CELLS)
  double keep_radius = 20.0;   // tiles whose centre is farther than this from the body (x, y) are forgotten [m]
  double sigma_floor = 0.005;  // added in quadrature to every hit's vertical standard deviation [m]
};

struct MapCell {
  double height = 0.0;    // [m]
  double variance = 0.0;  // [m²]
  int64_t hits = 0;
};

struct MapTile {
  int64_t tx = 0, ty = 0;      // tile indices: cells [tx·n, tx·n + n) x [ty·n, ty·n + n)
  std::vector<MapCell> cells;  // n·n, index jy·n + ix (x fastest)
  int64_t known = 0;           // cells with a hit
};

class ElevationMap {
 public:
  using Key = std::pair<int64_t, int64_t>;
  explicit ElevationMap(ElevationMapConfig config = {});
  const ElevationMapConfig& config() const { return config_; }

  // Fuses the scan's hits (in ray order) and returns the tiles it changed, in key order.
  std::vector<Key> fuse(const RangeScan& scan, double range_sigma);
  // Forgets the tiles farther than keep_radius from earth (x, y); returns how many.
  int forget_far(double x, double y);
  void clear() { tiles_.clear(); }
  // Replaces the tile at (tile.tx, tile.ty) by `tile` (a receiver's copy of the map: TERRAIN_TILE replaces that
  // tile); its `known` is recounted. Throws std::invalid_argument unless it holds tile_cells² cells.
  void put_tile(MapTile tile);

  // The cell under earth (x, y); nullopt when it is unknown (no hit, or its tile is not held).
  std::optional<MapCell> cell_at(double x, double y) const;
  const std::map<Key, MapTile>& tiles() const { return tiles_; }
  const MapTile* tile(const Key& k) const;
  int64_t known_cells() const;
  // Earth x, y of the corner of the tile's cell (0, 0) [m].
  std::pair<double, double> tile_origin(const Key& k) const;

 private:
  ElevationMapConfig config_;
  std::map<Key, MapTile> tiles_;  // ordered: the same publications in the same order on every run
};

}  // namespace asv
