#include "asv/foothold_stats.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "asv/body_state_t.hpp"
#include "asv/driver_command_t.hpp"
#include "asv/elevation_map.hpp"
#include "asv/energy_stability.hpp"
#include "asv/foothold_probe_t.hpp"
#include "asv/ground_contact_t.hpp"
#include "asv/leg_state_t.hpp"
#include "asv/messages.hpp"
#include "asv/terrain_footing.hpp"
#include "asv/touchdown_t.hpp"

namespace asv {

FootholdStats::FootholdStats(TransportRef transport) : subs_(std::move(transport), counters_) {
  subs_.on<foothold_probe_t>("FOOTHOLD_PROBE", [this](const foothold_probe_t& m, const std::string&) {
    if (m.leg < 1 || m.leg > kNumLegs) return;
    FootholdLegCounts& c = legs_[m.leg - 1];
    ++c.probes;
    c.not_found += !m.found;
    if (std::isfinite(m.shift)) c.max_shift = std::max(c.max_shift, m.shift);
    // the cells of the quality windows of the nominal and the chosen point (terrain_footing.hpp foothold_quality)
    const double cell = ElevationMapConfig{}.cell;
    const int w = FootholdSearchConfig{}.window;
    for (const double* p : {m.nominal, m.chosen}) {
      if (!std::isfinite(p[0]) || !std::isfinite(p[1])) continue;
      const auto i0 = static_cast<int64_t>(std::floor(p[0] / cell)), j0 = static_cast<int64_t>(std::floor(p[1] / cell));
      for (int dj = -w; dj <= w; ++dj)
        for (int di = -w; di <= w; ++di) cells_.emplace(i0 + di, j0 + dj);
    }
  });
  subs_.on<touchdown_t>("TOUCHDOWN", [this](const touchdown_t& m, const std::string&) {
    if (m.leg < 1 || m.leg > kNumLegs) return;
    FootholdLegCounts& c = legs_[m.leg - 1];
    if (m.contact)
      ++c.touchdowns;
    else
      ++c.faults;
    if (m.contact && std::isfinite(m.error)) c.max_error = std::max(c.max_error, std::abs(m.error));
    // a follower's touchdown (contact or fault) against the foothold its leader abandoned
    const int i = m.leg - 1;
    if (following_[i]) {
      following_[i] = false;
      const double off = (Vec3(m.foot[0], m.foot[1], m.foot[2]) - follow_[i]).norm();
      ++c.follower_touchdowns;
      if (!(off <= kFollowerTolerance)) ++c.search_failures;
      if (std::isfinite(off)) c.max_follower_offset = std::max(c.max_follower_offset, off);
    }
  });
  for (int leg = 1; leg <= kNumLegs; ++leg)
    subs_.on<leg_state_t>(leg_state_channel(leg), [this, leg](const leg_state_t& m, const std::string&) {
      const int i = leg - 1;
      const bool was = have_sub_[i];
      const int8_t before = sub_[i];
      const Vec3 stood = foot_[i];
      sub_tick_[i] = m.tick;
      sub_[i] = m.sub_phase;
      have_sub_[i] = true;
      foot_[i] = Vec3(m.foot_earth[0], m.foot_earth[1], m.foot_earth[2]);
      constexpr auto kSupport = static_cast<int8_t>(SubPhase::Support);
      constexpr auto kTransfer = static_cast<int8_t>(SubPhase::Transfer);
      // lift-off: the foothold it stood on is abandoned
      if (was && before == kSupport && m.sub_phase != kSupport && stood.allFinite())
        abandoned_[i] = stood, have_abandoned_[i] = true;
      // a follower's first transfer tick: the foothold it must step into is its leader's abandoned one (the
      // controller takes it then: walk_cycle.cpp follow_target); before its leader has ever lifted it steps into
      // init.c's preset oldfh, which no leg stood on: not checked
      if (gait_ == driver_command_t::GAIT_FTL && leg > 2 && was && before != kTransfer && m.sub_phase == kTransfer) {
        const int lead = i - 2;
        following_[i] = have_abandoned_[lead];
        if (following_[i])
          follow_[i] = abandoned_[lead];
        else
          ++legs_[i].preset_steps;
      }
    });
  subs_.on<body_state_t>("BODY_STATE", [this](const body_state_t& m, const std::string&) {
    body_tick_ = m.tick;
    const Vec3 p(m.position[0], m.position[1], m.position[2]);
    if (have_body_ && p.allFinite() && body_.allFinite()) distance_ += (p - body_).head<2>().norm();
    if (!have_body_) t_first_ = m.t;
    have_body_ = true;
    t_last_ = m.t;
    gait_ = m.gait;
    body_ = p;
  });
  subs_.on<ground_contact_t>("GROUND_CONTACT", [this](const ground_contact_t& m, const std::string&) {
    std::vector<Vec3> feet;
    for (int i = 0; i < kNumLegs; ++i) {
      if (sub_tick_[i] != m.tick || sub_[i] != static_cast<int8_t>(SubPhase::Support)) continue;
      ++support_ticks_;
      if (std::isfinite(m.clearance[i])) max_support_ = std::max(max_support_, std::abs(m.clearance[i]));
      if (foot_[i].allFinite()) feet.push_back(foot_[i]);
    }
    if (body_tick_ == m.tick && body_.allFinite() && !feet.empty()) {
      const double e = normalized_energy_stability_margin(body_, feet);
      if (e < min_esm_) min_esm_ = e, min_esm_tick_ = m.tick;
    }
  });
}

int64_t FootholdStats::probes() const {
  int64_t n = 0;
  for (const auto& c : legs_) n += c.probes;
  return n;
}

int64_t FootholdStats::search_failures() const {
  int64_t n = 0;
  for (const auto& c : legs_) n += c.search_failures;
  return n;
}

namespace {
template <typename F>
std::string per_leg(const PerLeg<FootholdLegCounts>& legs, const char* fmt, F f) {
  std::string s;
  for (int i = 0; i < kNumLegs; ++i) {
    char b[32];
    std::snprintf(b, sizeof b, fmt, f(legs[i]));
    s += (i ? " " : "") + std::string(b);
  }
  return s;
}
}  // namespace

std::string FootholdStats::text() const {
  auto lld = [](int64_t v) { return static_cast<long long>(v); };
  std::string s = "footholds (legs 1..6): probes " + per_leg(legs_, "%lld", [&](auto& c) { return lld(c.probes); }) +
                  ", none acceptable " + per_leg(legs_, "%lld", [&](auto& c) { return lld(c.not_found); }) +
                  ", touchdowns by contact " + per_leg(legs_, "%lld", [&](auto& c) { return lld(c.touchdowns); }) +
                  ", touchdown faults " + per_leg(legs_, "%lld", [&](auto& c) { return lld(c.faults); });
  double err = 0.0;
  for (const auto& c : legs_) err = std::max(err, c.max_error);
  char b[400];
  std::snprintf(b, sizeof b,
                "\n  feet on the terrain: touchdown height off the expected by up to %.3g m; supporting feet within "
                "%.3g m of the true ground (%lld leg-ticks)\n  energy stability margin: min %.3f m (%.1f kJ) at tick "
                "%lld",
                err, max_support_, lld(support_ticks_), min_esm_,
                min_esm_ * thesis::kVehicleMass * thesis::kGravity * 1e-3, lld(min_esm_tick_));
  s += b;
  if (gait_ == driver_command_t::GAIT_FTL) {
    double off = 0.0;
    int64_t n = 0, preset = 0;
    for (const auto& c : legs_)
      off = std::max(off, c.max_follower_offset), n += c.follower_touchdowns, preset += c.preset_steps;
    std::snprintf(b, sizeof b,
                  "\n  followers (legs 3..6): %lld touchdowns, up to %.3g m from the leader's abandoned foothold (and "
                  "%lld first steps into init.c's preset ones), search failures (> %.2g m) %s",
                  lld(n), off, lld(preset), kFollowerTolerance,
                  per_leg(legs_, "%lld", [&](auto& c) { return lld(c.search_failures); }).c_str());
    s += b;
  }
  std::snprintf(b, sizeof b, "\n  map cells the probes needed known: %lld; walked %.3f m in %.2f s", lld(map_cells()),
                distance_, duration());
  return s + b;
}

std::string FootholdStats::json() const {
  auto arr = [&](auto f) {
    std::string s = "[";
    for (int i = 0; i < kNumLegs; ++i) s += (i ? ", " : "") + f(legs_[i]);
    return s + "]";
  };
  auto num = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.17g", v);
    return std::string(b);
  };
  return "{\"probes\": " + arr([](auto& c) { return std::to_string(c.probes); }) +
         ", \"not_found\": " + arr([](auto& c) { return std::to_string(c.not_found); }) +
         ", \"touchdowns\": " + arr([](auto& c) { return std::to_string(c.touchdowns); }) +
         ", \"touchdown_faults\": " + arr([](auto& c) { return std::to_string(c.faults); }) +
         ", \"max_shift_m\": " + arr([&](auto& c) { return num(c.max_shift); }) +
         ", \"max_touchdown_error_m\": " + arr([&](auto& c) { return num(c.max_error); }) +
         ", \"max_support_clearance_m\": " + num(max_support_) +
         ", \"support_leg_ticks\": " + std::to_string(support_ticks_) +
         ", \"min_energy_margin_m\": " + (std::isfinite(min_esm_) ? num(min_esm_) : std::string("null")) +
         ", \"min_energy_margin_tick\": " + std::to_string(min_esm_tick_) +
         ", \"follower_touchdowns\": " + arr([](auto& c) { return std::to_string(c.follower_touchdowns); }) +
         ", \"search_failures\": " + arr([](auto& c) { return std::to_string(c.search_failures); }) +
         ", \"preset_steps\": " + arr([](auto& c) { return std::to_string(c.preset_steps); }) +
         ", \"max_follower_offset_m\": " + arr([&](auto& c) { return num(c.max_follower_offset); }) +
         ", \"map_cells\": " + std::to_string(map_cells()) + ", \"distance_m\": " + num(distance_) +
         ", \"duration_s\": " + num(duration()) + "}";
}

}  // namespace asv
