#include "asv/terrain.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace asv {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
double fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }  // quintic: C2 at the lattice
double fade_slope(double t) { return 30.0 * t * t * (t - 1.0) * (t - 1.0); }
Vec3 normal_from_gradient(double hx, double hy) { return Vec3(-hx, -hy, 1.0).normalized(); }
}  // namespace

const char* to_string(TerrainSpec::Kind k) {
  switch (k) {
    case TerrainSpec::Kind::Level:
      return "level";
    case TerrainSpec::Kind::Slope:
      return "slope";
    case TerrainSpec::Kind::Steps:
      return "steps";
    case TerrainSpec::Kind::Ditches:
      return "ditches";
    case TerrainSpec::Kind::Rough:
      return "rough";
    case TerrainSpec::Kind::Heightfield:
      return "heightfield";
  }
  return "?";
}

Terrain::Terrain(TerrainSpec spec) : spec_(std::move(spec)) {
  using K = TerrainSpec::Kind;
  switch (spec_.kind) {
    case K::Level:
      break;
    case K::Slope:
      tx_ = std::tan(spec_.pitch), ty_ = std::tan(spec_.roll);
      min_h_ = -kInf, max_h_ = kInf;
      break;
    case K::Steps:
      if (!(spec_.spacing > 0.0)) throw std::invalid_argument("terrain steps: spacing must be > 0");
      min_h_ = spec_.height < 0.0 ? (spec_.count > 0 ? spec_.count * spec_.height : -kInf) : 0.0;
      max_h_ = spec_.height > 0.0 ? (spec_.count > 0 ? spec_.count * spec_.height : kInf) : 0.0;
      break;
    case K::Ditches:
      if (!(spec_.spacing > spec_.width && spec_.width > 0.0))
        throw std::invalid_argument("terrain ditches: need spacing > width > 0");
      min_h_ = -spec_.depth;
      break;
    case K::Rough:
      if (!(spec_.correlation_length > 0.0))
        throw std::invalid_argument("terrain rough: correlation_length must be > 0");
      min_h_ = -spec_.amplitude, max_h_ = spec_.amplitude;
      break;
    case K::Heightfield: {
      const HeightGrid* g = spec_.grid.get();
      if (!g || g->nx < 2 || g->ny < 2 || g->heights.size() != static_cast<std::size_t>(g->nx) * g->ny ||
          !(g->resolution > 0.0))
        throw std::invalid_argument("terrain heightfield: the grid needs at least 2 x 2 samples and a resolution > 0");
      const auto mm = std::minmax_element(g->heights.begin(), g->heights.end());
      min_h_ = *mm.first, max_h_ = *mm.second;
      break;
    }
  }
}

double Terrain::profile(double x) const {
  const TerrainSpec& s = spec_;
  if (x < s.start) return 0.0;
  const double k = std::floor((x - s.start) / s.spacing);
  if (s.kind == TerrainSpec::Kind::Steps) {
    double n = k + 1.0;  // risers passed
    if (s.count > 0) n = std::min(n, static_cast<double>(s.count));
    return n * s.height;
  }
  if (s.count > 0 && k >= s.count) return 0.0;  // ditches: past the last one
  return x - (s.start + k * s.spacing) < s.width ? -s.depth : 0.0;
}

double Terrain::next_edge(double x, double dir) const {
  const TerrainSpec& s = spec_;
  const double kf = std::floor((x - s.start) / s.spacing);
  const double last = s.count > 0 ? s.count - 1.0 : kInf;
  double best = dir > 0 ? kInf : -kInf;
  for (double k = std::max(0.0, kf - 1.0); k <= std::min(last, std::max(0.0, kf + 2.0)); k += 1.0) {
    const double base = s.start + k * s.spacing;
    const double edges[2] = {base, base + s.width};
    for (int e = 0; e < (s.kind == TerrainSpec::Kind::Ditches ? 2 : 1); ++e) {
      const double v = edges[e];
      if (dir > 0 && v > x) best = std::min(best, v);
      if (dir < 0 && v < x) best = std::max(best, v);
    }
  }
  return best;
}

double Terrain::rough(double x, double y, double* dhdx, double* dhdy) const {
  const double l = spec_.correlation_length, a = spec_.amplitude;
  const double gx = x / l, gy = y / l;
  const double fx0 = std::floor(gx), fy0 = std::floor(gy);
  const int64_t ix = static_cast<int64_t>(fx0), iy = static_cast<int64_t>(fy0);
  const uint64_t base = splitmix64(spec_.seed);
  auto lattice = [&](int64_t i, int64_t j) {
    const uint64_t key =
        base ^ (static_cast<uint64_t>(i) * 0xd6e8feb86659fd93ULL) ^ (static_cast<uint64_t>(j) * 0xa0761d6478bd642fULL);
    return a * (2.0 * unit_double(splitmix64(key)) - 1.0);
  };
  const double v00 = lattice(ix, iy), v10 = lattice(ix + 1, iy), v01 = lattice(ix, iy + 1),
               v11 = lattice(ix + 1, iy + 1);
  const double tx = gx - fx0, ty = gy - fy0;
  const double ux = fade(tx), uy = fade(ty);
  const double lo = v00 + (v10 - v00) * ux, hi = v01 + (v11 - v01) * ux;
  if (dhdx) *dhdx = fade_slope(tx) / l * ((v10 - v00) * (1.0 - uy) + (v11 - v01) * uy);
  if (dhdy) *dhdy = fade_slope(ty) / l * (hi - lo);
  return lo + (hi - lo) * uy;
}

double Terrain::grid(double x, double y, double* dhdx, double* dhdy) const {
  const HeightGrid& g = *spec_.grid;
  double gx = (x - g.origin_x) / g.resolution, gy = (y - g.origin_y) / g.resolution;
  const bool in_x = gx > 0.0 && gx<g.nx - 1.0, in_y = gy> 0.0 && gy < g.ny - 1.0;
  gx = std::clamp(gx, 0.0, g.nx - 1.0), gy = std::clamp(gy, 0.0, g.ny - 1.0);
  const int i = std::min(static_cast<int>(gx), g.nx - 2), j = std::min(static_cast<int>(gy), g.ny - 2);
  const double fx = gx - i, fy = gy - j;
  auto at = [&](int ii, int jj) { return static_cast<double>(g.heights[static_cast<std::size_t>(jj) * g.nx + ii]); };
  const double h00 = at(i, j), h10 = at(i + 1, j), h01 = at(i, j + 1), h11 = at(i + 1, j + 1);
  const double lo = h00 + (h10 - h00) * fx, hi = h01 + (h11 - h01) * fx;
  if (dhdx) *dhdx = in_x ? ((h10 - h00) * (1.0 - fy) + (h11 - h01) * fy) / g.resolution : 0.0;
  if (dhdy) *dhdy = in_y ? (hi - lo) / g.resolution : 0.0;
  return lo + (hi - lo) * fy;
}

double Terrain::height(double x, double y) const {
  using K = TerrainSpec::Kind;
  switch (spec_.kind) {
    case K::Level:
      return 0.0;
    case K::Slope:
      return tx_ * x + ty_ * y;
    case K::Steps:
    case K::Ditches:
      return profile(x);
    case K::Rough:
      return rough(x, y, nullptr, nullptr);
    case K::Heightfield:
      return grid(x, y, nullptr, nullptr);
  }
  return 0.0;
}

Vec3 Terrain::normal(double x, double y) const {
  using K = TerrainSpec::Kind;
  double hx = 0.0, hy = 0.0;
  switch (spec_.kind) {
    case K::Level:
    case K::Steps:
    case K::Ditches:
      return Vec3::UnitZ();
    case K::Slope:
      return normal_from_gradient(tx_, ty_);
    case K::Rough:
      rough(x, y, &hx, &hy);
      return normal_from_gradient(hx, hy);
    case K::Heightfield:
      grid(x, y, &hx, &hy);
      return normal_from_gradient(hx, hy);
  }
  return Vec3::UnitZ();
}

std::optional<RayHit> Terrain::cast(const Vec3& origin, const Vec3& direction, double max_range) const {
  using K = TerrainSpec::Kind;
  if (!(max_range > 0.0) || !origin.allFinite() || !direction.allFinite()) return std::nullopt;
  switch (spec_.kind) {
    case K::Level:
    case K::Slope:
      return cast_plane(origin, direction, max_range);
    case K::Steps:
    case K::Ditches:
      return cast_profile(origin, direction, max_range);
    case K::Rough:
    case K::Heightfield:
      return cast_march(origin, direction, max_range);
  }
  return std::nullopt;
}

std::optional<RayHit> Terrain::cast_plane(const Vec3& o, const Vec3& d, double max_range) const {
  const double f0 = o.z() - (tx_ * o.x() + ty_ * o.y());  // height above the plane, along z
  const double rate = d.z() - (tx_ * d.x() + ty_ * d.y());
  if (!(f0 > 0.0) || !(rate < 0.0)) return std::nullopt;
  const double s = f0 / -rate;
  if (s > max_range) return std::nullopt;
  return RayHit{s, o + s * d};
}

std::optional<RayHit> Terrain::cast_profile(const Vec3& o, const Vec3& d, double max_range) const {
  // h depends on x only and is constant between edges: walk the ray edge by edge; in each piece it meets the tread
  // (z = h) or, on entering the piece below its tread, the wall at the edge
  if (!(o.z() > profile(o.x()))) return std::nullopt;
  const double dir = d.x() > 0.0 ? 1.0 : d.x() < 0.0 ? -1.0 : 0.0;
  double s = 0.0, x = o.x();
  const int max_pieces =
      4 +
      static_cast<int>(2.0 * max_range /
                       std::min(spec_.spacing, spec_.kind == TerrainSpec::Kind::Ditches ? spec_.width : spec_.spacing));
  for (int n = 0; n < max_pieces; ++n) {
    const double xe = dir == 0.0 ? kInf : next_edge(x, dir);
    const double s_exit = std::isfinite(xe) ? std::min(max_range, (xe - o.x()) / d.x()) : max_range;
    const double mid = std::isfinite(xe) ? 0.5 * (x + xe) : x + (dir == 0.0 ? 0.0 : dir);
    const double h = profile(mid);
    const double z_enter = o.z() + s * d.z();
    if (s > 0.0 && z_enter <= h) return RayHit{s, Vec3(o.x() + s * d.x(), o.y() + s * d.y(), z_enter)};  // a wall
    if (d.z() < 0.0) {
      const double s_hit = (h - o.z()) / d.z();
      if (s_hit >= s && s_hit <= s_exit) return RayHit{s_hit, Vec3(o.x() + s_hit * d.x(), o.y() + s_hit * d.y(), h)};
    }
    if (s_exit >= max_range) return std::nullopt;
    s = s_exit, x = xe;
  }
  return std::nullopt;
}

std::optional<RayHit> Terrain::cast_march(const Vec3& o, const Vec3& d, double max_range) const {
  auto above = [&](double s) { return o.z() + s * d.z() - height(o.x() + s * d.x(), o.y() + s * d.y()); };
  if (!(above(0.0) > 0.0)) return std::nullopt;
  // the ray can meet the ground only while it is between the lowest and the highest ground
  double s_a = 0.0, s_b = max_range;
  if (d.z() < 0.0) {
    s_a = std::max(0.0, (o.z() - max_h_) / -d.z());
    s_b = std::min(max_range, (o.z() - min_h_) / -d.z());
  } else if (o.z() > max_h_) {
    return std::nullopt;
  }
  if (s_a > s_b) return std::nullopt;
  const double step =
      spec_.kind == TerrainSpec::Kind::Rough ? kMarchStep * spec_.correlation_length : 0.5 * spec_.grid->resolution;
  double prev = s_a;
  if (!(above(prev) > 0.0)) return RayHit{prev, o + prev * d};  // (only at s_a = 0, excluded above)
  for (int i = 1;; ++i) {
    const double s = std::min(s_b, s_a + i * step);
    if (!(above(s) > 0.0)) {
      double lo = prev, hi = s;  // above(lo) > 0 >= above(hi)
      while (hi - lo > kRangeTolerance) {
        const double m = 0.5 * (lo + hi);
        (above(m) > 0.0 ? lo : hi) = m;
      }
      return RayHit{hi, o + hi * d};
    }
    if (s >= s_b) return std::nullopt;
    prev = s;
  }
}

double NormalStream::next() {
  double sum = 0.0;
  for (int i = 0; i < 12; ++i) {
    sum += unit_double(splitmix64(state_));
    state_ += 0x9e3779b97f4a7c15ULL;
  }
  return sum - 6.0;
}

}  // namespace asv
