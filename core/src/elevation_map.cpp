#include "asv/elevation_map.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace asv {

namespace {
int64_t floor_div(int64_t a, int64_t b) { return a / b - ((a % b != 0) && ((a < 0) != (b < 0))); }
}  // namespace

ElevationMap::ElevationMap(ElevationMapConfig config) : config_(config) {
  if (!(config_.cell > 0.0) || config_.tile_cells < 1 || !(config_.keep_radius > 0.0) || !(config_.sigma_floor > 0.0))
    throw std::invalid_argument("elevation map: cell > 0, tile_cells >= 1, keep_radius > 0 and sigma_floor > 0");
}

std::vector<ElevationMap::Key> ElevationMap::fuse(const RangeScan& scan, double range_sigma) {
  const int64_t n = config_.tile_cells;
  std::vector<Key> changed;
  for (const RangeReturn& r : scan.rays) {
    if (!r.hit) continue;
    const int64_t i = static_cast<int64_t>(std::floor(r.point.x() / config_.cell));
    const int64_t j = static_cast<int64_t>(std::floor(r.point.y() / config_.cell));
    const Key k{floor_div(i, n), floor_div(j, n)};
    auto it = tiles_.find(k);
    if (it == tiles_.end()) {
      MapTile t;
      t.tx = k.first, t.ty = k.second;
      t.cells.assign(static_cast<std::size_t>(n * n), MapCell{});
      it = tiles_.emplace(k, std::move(t)).first;
    }
    MapTile& t = it->second;
    MapCell& c = t.cells[static_cast<std::size_t>((j - k.second * n) * n + (i - k.first * n))];
    const double sz = range_sigma * std::abs(r.direction.z());
    const double m = sz * sz + config_.sigma_floor * config_.sigma_floor;  // the hit's variance
    if (c.hits == 0) {
      c.height = r.point.z(), c.variance = m;
      ++t.known;
    } else {
      const double gain = c.variance / (c.variance + m);
      c.height += gain * (r.point.z() - c.height);
      c.variance = c.variance * m / (c.variance + m);
    }
    ++c.hits;
    if (std::find(changed.begin(), changed.end(), k) == changed.end()) changed.push_back(k);
  }
  std::sort(changed.begin(), changed.end());
  return changed;
}

void ElevationMap::put_tile(MapTile t) {
  const auto n = static_cast<std::size_t>(config_.tile_cells);
  if (t.cells.size() != n * n)
    throw std::invalid_argument("elevation map: a tile holds " + std::to_string(n * n) + " cells, not " +
                                std::to_string(t.cells.size()));
  t.known = 0;
  for (const MapCell& c : t.cells) t.known += c.hits > 0;
  const Key k{t.tx, t.ty};
  tiles_[k] = std::move(t);
}

std::pair<double, double> ElevationMap::tile_origin(const Key& k) const {
  const double span = config_.cell * config_.tile_cells;
  return {static_cast<double>(k.first) * span, static_cast<double>(k.second) * span};
}

int ElevationMap::forget_far(double x, double y) {
  const double half = 0.5 * config_.cell * config_.tile_cells;
  int dropped = 0;
  for (auto it = tiles_.begin(); it != tiles_.end();) {
    const auto o = tile_origin(it->first);
    const double dx = o.first + half - x, dy = o.second + half - y;
    if (std::sqrt(dx * dx + dy * dy) > config_.keep_radius) {
      it = tiles_.erase(it);
      ++dropped;
    } else {
      ++it;
    }
  }
  return dropped;
}

const MapTile* ElevationMap::tile(const Key& k) const {
  auto it = tiles_.find(k);
  return it == tiles_.end() ? nullptr : &it->second;
}

std::optional<MapCell> ElevationMap::cell_at(double x, double y) const {
  if (!std::isfinite(x) || !std::isfinite(y)) return std::nullopt;
  const int64_t n = config_.tile_cells;
  const int64_t i = static_cast<int64_t>(std::floor(x / config_.cell));
  const int64_t j = static_cast<int64_t>(std::floor(y / config_.cell));
  const MapTile* t = tile({floor_div(i, n), floor_div(j, n)});
  if (!t) return std::nullopt;
  const MapCell& c = t->cells[static_cast<std::size_t>((j - t->ty * n) * n + (i - t->tx * n))];
  if (c.hits == 0) return std::nullopt;
  return c;
}

int64_t ElevationMap::known_cells() const {
  int64_t k = 0;
  for (const auto& [key, t] : tiles_) k += t.known;
  return k;
}

}  // namespace asv
