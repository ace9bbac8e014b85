#include "asv/terrain_node.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include "asv/input_checks.hpp"
#include "asv/messages.hpp"

namespace asv {

terrain_t level_checkerboard(int64_t seq, int64_t utime) {
  terrain_t t{};
  t.utime = utime;
  t.seq = seq;
  t.kind = terrain_t::KIND_LEVEL;
  t.plane[0] = 0.0, t.plane[1] = 0.0, t.plane[2] = 1.0, t.plane[3] = 0.0;  // support.c: z = 0
  t.square_size = 1.0;
  t.color_a = 0x2e8b3a;  // green
  t.color_b = 0xf2f2f2;  // white
  t.grid_nx = 0, t.grid_ny = 0;
  t.grid_step = 0.0;
  return t;
}

terrain_tile_t make_terrain_tile(const ElevationMap& map, const ElevationMap::Key& key, int64_t tick, double t,
                                 int64_t scan, int64_t utime) {
  terrain_tile_t m{};
  m.utime = utime;
  m.tick = tick;
  m.t = t;
  m.scan = scan;
  m.tile_x = static_cast<int32_t>(key.first);
  m.tile_y = static_cast<int32_t>(key.second);
  const auto o = map.tile_origin(key);
  m.origin[0] = o.first, m.origin[1] = o.second;
  m.cell_size = map.config().cell;
  const int n = terrain_tile_t::CELLS;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const MapTile* tile = map.tile(key);
  m.known = tile ? static_cast<int32_t>(tile->known) : 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const MapCell* c =
          tile && map.config().tile_cells == n ? &tile->cells[static_cast<std::size_t>(j * n + i)] : nullptr;
      const bool known = c && c->hits > 0;
      m.height[j][i] = known ? static_cast<float>(c->height) : nan;
      m.sigma[j][i] = known ? static_cast<float>(std::sqrt(c->variance)) : nan;
      m.hits[j][i] = known ? static_cast<int32_t>(std::min<int64_t>(c->hits, 2147483647)) : 0;
    }
  return m;
}

TerrainNode::TerrainNode(TransportRef transport, Clock clock, TerrainNodeOptions options)
    : lcm_(std::move(transport)),
      clock_(std::move(clock)),
      opt_(std::move(options)),
      rangefinder_(opt_.rangefinder),
      map_([this] {
        ElevationMapConfig c = opt_.map;
        c.tile_cells = terrain_tile_t::CELLS;  // the tiles go out as terrain_tile_t
        return c;
      }()) {
  if (!opt_.terrain) return;
  subs_ = std::make_unique<Subscriptions>(lcm_, counters_);
  subs_->on<body_state_t>("BODY_STATE", [this](const body_state_t& b, const std::string&) { on_body(b); });
}

void TerrainNode::publish_now() {
  const int64_t now = clock_();
  publish(lcm_, "TERRAIN", level_checkerboard(++seq_, now));
  last_us_ = now;
}

void TerrainNode::poll(int64_t now_us, int64_t period_us) {
  if (seq_ == 0 || now_us - last_us_ >= period_us) publish_now();
}

void TerrainNode::on_body(const body_state_t& b) {
  // hostile input (input_checks.hpp; docs/security.md); each tick once, in order
  if (!admit(counters_, check_body_state(b, InputContext{0.0, clock_()}))) return;
  const bool finite = std::isfinite(b.position[0]) && std::isfinite(b.position[1]) && std::isfinite(b.position[2]) &&
                      std::isfinite(b.euler[0]) && std::isfinite(b.euler[1]) && std::isfinite(b.euler[2]) &&
                      b.dt > 0.0 && std::isfinite(b.dt);
  if (!finite || b.tick <= last_tick_) {
    ++counters_.rejected;
    return;
  }
  last_tick_ = b.tick;
  if (b.tick % rangefinder_.every(b.dt) == 0) {
    Pose pose;
    pose.position = Vec3(b.position[0], b.position[1], b.position[2]);
    pose.roll = b.euler[0], pose.pitch = b.euler[1], pose.yaw = b.euler[2];
    const RangeScan scan = rangefinder_.scan(pose, *opt_.terrain, b.tick);
    ++scans_;
    rays_ += static_cast<int64_t>(scan.rays.size());
    hits_ += scan.hits;
    map_.forget_far(pose.position.x(), pose.position.y());
    for (const ElevationMap::Key& k : map_.fuse(scan, rangefinder_.config().range_sigma))
      if (publish(lcm_, "TERRAIN_TILE", make_terrain_tile(map_, k, b.tick, b.t, scans_, clock_()))) ++tiles_published_;
  }
  if (opt_.acknowledge) {
    publish(lcm_, "TICK_ACK", make_tick_ack(b.tick, opt_.name, clock_()));
  }
}

std::string TerrainNode::summary() const {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "terrain model: %lld scans, %lld of %lld rays hit, %lld map cells known, %lld tiles published",
                static_cast<long long>(scans_), static_cast<long long>(hits_), static_cast<long long>(rays_),
                static_cast<long long>(map_.known_cells()), static_cast<long long>(tiles_published_));
  return buf;
}

}  // namespace asv
