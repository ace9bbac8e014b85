// The true terrain (docs/terrain.md): the ground's height z = h(x, y) over the earth frame, its normal and an exact
// ray cast. Pure: the heightfield's samples come in loaded (common/terrain_file.hpp reads PNG and CSV files).
// Kinds: level (z = 0, support.c), slope, steps, ditches, rough (seeded value noise) and heightfield.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "asv/types.hpp"

namespace asv {

// A regular grid of heights: sample (i, j) at earth (origin_x + i·resolution, origin_y + j·resolution),
// heights[j·nx + i] [m]. Between samples bilinear; outside the grid the height of the nearest edge sample.
struct HeightGrid {
  int nx = 0, ny = 0;
  double resolution = 0.1;  // sample spacing [m]
  double origin_x = 0.0, origin_y = 0.0;
  std::vector<float> heights;
  double extent_x() const { return (nx - 1) * resolution; }
  double extent_y() const { return (ny - 1) * resolution; }
};

struct TerrainSpec {
  enum class Kind { Level, Slope, Steps, Ditches, Rough, Heightfield };
  Kind kind = Kind::Level;
  // slope: the ground rises by tan(pitch) per metre along earth +x and by tan(roll) along +y, through the origin
  double pitch = 0.0, roll = 0.0;  // [rad], |.| <= 15 deg
  // steps: treads of `spacing` along +x, the first riser at x = start, each riser `height` (< 0: down);
  // `count` risers (0: without end). ditches: trenches across x (walls parallel to y), `width` wide and `depth` deep,
  // one every `spacing` from x = start (the first one's near wall), `count` of them (0: without end).
  double height = 0.0, spacing = 0.0, start = 0.0, width = 0.0, depth = 0.0;
  int count = 0;
  // rough: value noise on a square lattice of `correlation_length`, lattice heights uniform in [-amplitude,
  // amplitude] from SplitMix64 of (seed, cell), quintic-faded between them: |h| <= amplitude
  double amplitude = 0.0, correlation_length = 1.0;
  uint64_t seed = 0;
  // heightfield: the loaded grid (shared: a 100 m course at 0.1 m is 1e6 samples)
  std::shared_ptr<const HeightGrid> grid;
  std::string file;  // where the grid came from (messages, metadata)
};

const char* to_string(TerrainSpec::Kind k);

// A ray's first intersection with the ground.
struct RayHit {
  double range = 0.0;         // distance from the origin along the (unit) direction [m]
  Vec3 point = Vec3::Zero();  // earth frame [m]
};

class Terrain {
 public:
  explicit Terrain(TerrainSpec spec);
  const TerrainSpec& spec() const { return spec_; }

  double height(double x, double y) const;  // ground height under earth (x, y) [m]
  Vec3 normal(double x, double y) const;    // unit upward normal (on a riser or a wall: the tread's, +z)
  // Lowest and highest ground anywhere [m] (ray casts start and end their search there).
  double min_height() const { return min_h_; }
  double max_height() const { return max_h_; }

  // First hit of the ray origin + s·direction, 0 < s <= max_range (direction: unit); nullopt when it meets no
  // ground within max_range or starts below the ground. Exact for level, slope, steps and ditches (a plane, or the
  // piecewise-constant profile cell by cell: treads and the vertical walls); for rough and heightfield a march of
  // kMarchStep·(the terrain's length scale) between the heights min_height..max_height, then bisection to
  // kRangeTolerance.
  std::optional<RayHit> cast(const Vec3& origin, const Vec3& direction, double max_range) const;

  static constexpr double kRangeTolerance = 1e-6;  // [m], the bisection's end
  static constexpr double kMarchStep = 0.1;        // march step per correlation length / per grid sample [-]

 private:
  double profile(double x) const;                // steps, ditches: h(x)
  double next_edge(double x, double dir) const;  // steps, ditches: the next discontinuity beyond x along dir
  std::optional<RayHit> cast_plane(const Vec3& o, const Vec3& d, double max_range) const;
  std::optional<RayHit> cast_profile(const Vec3& o, const Vec3& d, double max_range) const;
  std::optional<RayHit> cast_march(const Vec3& o, const Vec3& d, double max_range) const;
  double rough(double x, double y, double* dhdx, double* dhdy) const;
  double grid(double x, double y, double* dhdx, double* dhdy) const;

  TerrainSpec spec_;
  double tx_ = 0.0, ty_ = 0.0;  // slope: tan(pitch), tan(roll)
  double min_h_ = 0.0, max_h_ = 0.0;
};

// The ground under earth (x, y) of a plant: the terrain's height when there is one, else the level z = level_z (a
// run without a scenario "terrain").
inline double ground_under(const std::shared_ptr<const Terrain>& terrain, double level_z, double x, double y) {
  return terrain ? terrain->height(x, y) : level_z;
}

// SplitMix64 (Steele, Lea, Flood 2014): the project's stated generator for everything seeded on the terrain path.
inline uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
// uniform in [0, 1) from the top 53 bits
inline double unit_double(uint64_t x) { return static_cast<double>(x >> 11) * 0x1.0p-53; }

// A deterministic stream of standard normal deviates, the same on every platform: each is the sum of 12 uniforms
// of SplitMix64 minus 6 (Irwin-Hall: mean 0, variance 1, bounded by +-6), additions only, no libm.
class NormalStream {
 public:
  explicit NormalStream(uint64_t seed) : state_(seed) {}
  double next();

 private:
  uint64_t state_;
};

}  // namespace asv
