// A leg controller on a terrain (docs/terrain.md "The controller on terrain"): its copy of the elevation map from
// TERRAIN_TILE, its foot's contact from GROUND_CONTACT, and what the terrain trajectory reports (FOOTHOLD_PROBE,
// TOUCHDOWN; a touchdown fault also as an EVENT).
#include <cmath>
#include <cstdio>

#include "asv/event_t.hpp"
#include "asv/foothold_probe_t.hpp"
#include "asv/leg_node.hpp"
#include "asv/touchdown_t.hpp"

namespace asv {

void LegNode::subscribe_terrain() {
  subs_.on<terrain_tile_t>("TERRAIN_TILE", [this](const terrain_tile_t& m, const std::string&) { on_tile(m); });
  subs_.on<ground_contact_t>("GROUND_CONTACT",
                             [this](const ground_contact_t& m, const std::string&) { on_contact(m); });
}

void LegNode::on_tile(const terrain_tile_t& m) {
  if (paused_) return;
  const int n = map_.config().tile_cells;
  // a tile of another grid, or with non-finite placement, is refused (counted)
  if (n != terrain_tile_t::CELLS || !(std::abs(m.cell_size - map_.config().cell) < 1e-9) ||
      !std::isfinite(m.origin[0]) || !std::isfinite(m.origin[1]))
    return counters_.reject(input_rejections_t::REASON_OUT_OF_RANGE);
  MapTile t;
  t.tx = m.tile_x, t.ty = m.tile_y;
  t.cells.assign(static_cast<std::size_t>(n * n), MapCell{});
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix) {
      MapCell& c = t.cells[static_cast<std::size_t>(iy * n + ix)];
      const double h = m.height[iy][ix], sg = m.sigma[iy][ix];
      if (m.hits[iy][ix] <= 0 || !std::isfinite(h) || !std::isfinite(sg)) continue;  // unknown
      c.height = h, c.variance = sg * sg, c.hits = m.hits[iy][ix];
    }
  map_.put_tile(std::move(t));
}

void LegNode::on_contact(const ground_contact_t& m) {
  if (paused_) return;
  const int i = leg() - 1;
  if (!std::isfinite(m.clearance[i])) return counters_.reject(input_rejections_t::REASON_NON_FINITE);
  // only the contact of the tick this leg has just done counts (it answers that tick's LEG_STATE_N): an older or
  // a forged later tick cannot stand in for it
  if (m.tick != last_tick_)
    return counters_.reject(m.tick < last_tick_ ? input_rejections_t::REASON_TICK_OLD
                                                : input_rejections_t::REASON_TICK_AHEAD);
  contact_tick_ = m.tick;
  contact_ = m.contact[i];
  clearance_ = m.clearance[i];
}

void LegNode::add_terrain_input(LegTickCommand& cmd) const {
  TerrainFootInput in;
  in.map = &map_;
  // the plant's contact of the tick before this one (it came before this LEG_COMMAND: docs/terrain.md); missing
  // (realtime, a late plant): no contact, the foot goes on down
  if (contact_tick_ == cmd.tick - 1 && !cmd.reset) {
    in.contact = contact_;
    in.clearance = clearance_;
  }
  cmd.terrain = in;
}

void LegNode::publish_terrain(const LegTickResult& r, int64_t tick, double t, Gait gait) {
  const TerrainFootReport& rep = r.terrain;
  if (rep.probe) {
    const FootholdProbe& p = *rep.probe;
    ++probes_;
    foothold_probe_t m{};
    m.utime = clock_();
    m.tick = tick;
    m.t = t;
    m.leg = static_cast<int8_t>(leg());
    m.gait = gait == Gait::Wave ? foothold_probe_t::GAIT_WAVE : foothold_probe_t::GAIT_FTL;
    m.found = p.found;
    for (int j = 0; j < 3; ++j) m.nominal[j] = p.nominal[j], m.chosen[j] = p.chosen[j];
    m.shift = (p.chosen - p.nominal).head<2>().norm();
    m.candidates = p.candidates;
    m.window_known = p.quality.cells;
    m.residual = p.quality.residual;
    m.slope = p.quality.slope;
    publish(lcm_, "FOOTHOLD_PROBE", m);
  }
  if (rep.touched_down || rep.fault) {
    touchdown_t m{};
    m.utime = clock_();
    m.tick = tick;
    m.t = t;
    m.leg = static_cast<int8_t>(leg());
    m.contact = rep.touched_down;
    m.expected_z = rep.expected_z;
    for (int j = 0; j < 3; ++j) m.foot[j] = rep.foot[j];
    m.error = rep.foot.z() - rep.expected_z;
    publish(lcm_, "TOUCHDOWN", m);
  }
  if (rep.fault) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "touchdown fault: no ground down to %.2f m below the expected height %.3f m (the foot stopped at "
                  "%.3f m)",
                  rep.expected_z - rep.foot.z(), rep.expected_z, rep.foot.z());
    event(event_t::SEV_ERROR, event_t::KIND_LEG_FAULT, text);
  }
}

void LegNode::track_touchdown_fault(const LegTickCommand& cmd, const LegTickResult& r) {
  const bool on_ground = r.terrain.touched_down || (cmd.terrain && cmd.terrain->contact);
  if (r.terrain.fault)
    touchdown_fault_ = true;
  else if (touchdown_fault_ && (on_ground || cmd.reset)) {
    touchdown_fault_ = false;
    event(event_t::SEV_INFO, event_t::KIND_LEG_RECOVERED,
          cmd.reset ? "touchdown fault cleared by the reset" : "touchdown fault cleared: the foot is on the ground");
  }
}

}  // namespace asv
