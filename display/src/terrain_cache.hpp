// The renderer's compiled terrain (private to display/src): the true terrain's heightfield in chunks of 6.4 m at
// three resolutions and the map's tiles, each an OpenGL display list, rebuilt only when what they show changes.
#pragma once

#include <cstdint>
#include <map>
#include <tuple>
#include <utility>

#include "asv/render/renderer.hpp"
#include "asv/support_plane.hpp"

namespace asv::render {

const Vec3& light_direction();  // the main light's direction (toward it), earth frame: behind the chase camera, high
void ground_fog(bool on);       // the ground's linear fog to the sky's haze (30 m .. 75 m), on or off
// The support plane through the frame's supporting feet (FittedSupportPlane), and its height at (x, y) [m].
SupportPlane support_plane_of(const SceneState& s);
double plane_z(const SupportPlane& p, double x, double y);

struct TerrainChunk {
  unsigned list = 0;
  double zmin = 0.0, zmax = 0.0;  // its heights, skirts included (culling)
  int64_t used = 0;               // the frame that drew it last
};

struct Renderer::TerrainCache {
  using Chunk = TerrainChunk;
  const Terrain* terrain = nullptr;                           // what the chunks were built from
  std::map<std::tuple<int, int64_t, int64_t>, Chunk> chunks;  // (level, chunk x, chunk y)
  struct Tile {
    unsigned list = 0;
    uint64_t version = 0;  // the map version it was built at
  };
  std::map<std::pair<int32_t, int32_t>, Tile> tiles;
  const TerrainScene* map_of = nullptr;
  double map_lo = 0.0, map_hi = 0.0;
  int64_t frame = 0;
  ~TerrainCache();
  void clear_chunks();
  void clear_tiles();
};

}  // namespace asv::render
