#include "asv/render/terrain_scene.hpp"

#include <cmath>

#include "asv/scenario.hpp"

namespace asv::render {

TerrainScene::TerrainScene(std::shared_ptr<const Terrain> truth, RangefinderConfig rangefinder)
    : truth_(std::move(truth)) {
  if (truth_) rangefinder_.emplace(rangefinder);
}

void TerrainScene::body(const body_state_t& b) {
  if (last_tick_ >= 0 && b.tick <= last_tick_) {  // a reset: a new run
    tiles_.clear();
    ++map_version_;
    map_lo_ = 1.0, map_hi_ = -1.0;
    probes_ = {};
    scan_body_.reset();
    scan_.reset();
  }
  last_tick_ = b.tick;
  if (!rangefinder_ || !(b.dt > 0.0)) return;
  if (b.tick % rangefinder_->every(b.dt) == 0) {  // the terrain model's rule (terrain_model/)
    scan_body_ = b;
    scan_.reset();
  }
}

bool TerrainScene::tile(const terrain_tile_t& t) {
  constexpr double kCell = 0.1;
  const double span = kCell * terrain_tile_t::CELLS;
  if (!(std::fabs(t.cell_size - kCell) < 1e-9) || !std::isfinite(t.origin[0]) || !std::isfinite(t.origin[1]) ||
      std::fabs(t.origin[0] - t.tile_x * span) > 1e-6 || std::fabs(t.origin[1] - t.tile_y * span) > 1e-6)
    return false;
  ++map_version_;
  tiles_[{t.tile_x, t.tile_y}] = HeldTile{t, map_version_};
  map_lo_ = 1.0, map_hi_ = -1.0;
  for (const auto& kv : tiles_)
    for (const auto& row : kv.second.tile.height)
      for (const float h : row) {
        if (!std::isfinite(h)) continue;
        if (map_lo_ > map_hi_) {
          map_lo_ = map_hi_ = h;
        } else {
          map_lo_ = std::min(map_lo_, double(h));
          map_hi_ = std::max(map_hi_, double(h));
        }
      }
  return true;
}

bool TerrainScene::probe(const foothold_probe_t& p) {
  if (p.leg < 1 || p.leg > 6) return false;
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(p.nominal[k]) || !std::isfinite(p.chosen[k])) return false;
  probes_[size_t(p.leg - 1)] = p;
  return true;
}

const RangeScan* TerrainScene::scan() const {
  if (!truth_ || !rangefinder_ || !scan_body_) return nullptr;
  if (!scan_) {
    const body_state_t& b = *scan_body_;
    Pose pose;
    pose.position = Vec3(b.position[0], b.position[1], b.position[2]);
    pose.roll = b.euler[0], pose.pitch = b.euler[1], pose.yaw = b.euler[2];
    scan_ = rangefinder_->scan(pose, *truth_, b.tick);
  }
  return &*scan_;
}

TerrainScene terrain_scene_from_scenario(const std::string& path) {
  const Scenario s = load_scenario(path);
  if (!s.terrain) return TerrainScene{};
  return TerrainScene(std::make_shared<const Terrain>(s.terrain->spec), s.terrain->rangefinder);
}

}  // namespace asv::render
