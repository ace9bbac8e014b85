#include "asv/foothold_stats.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "asv/body_state_t.hpp"
#include "asv/energy_stability.hpp"
#include "asv/foothold_probe_t.hpp"
#include "asv/ground_contact_t.hpp"
#include "asv/leg_state_t.hpp"
#include "asv/messages.hpp"
#include "asv/touchdown_t.hpp"

namespace asv {

FootholdStats::FootholdStats(TransportRef transport) : subs_(std::move(transport), counters_) {
  subs_.on<foothold_probe_t>("FOOTHOLD_PROBE", [this](const foothold_probe_t& m, const std::string&) {
    if (m.leg < 1 || m.leg > kNumLegs) return;
    FootholdLegCounts& c = legs_[m.leg - 1];
    ++c.probes;
    c.not_found += !m.found;
    if (std::isfinite(m.shift)) c.max_shift = std::max(c.max_shift, m.shift);
  });
  subs_.on<touchdown_t>("TOUCHDOWN", [this](const touchdown_t& m, const std::string&) {
    if (m.leg < 1 || m.leg > kNumLegs) return;
    FootholdLegCounts& c = legs_[m.leg - 1];
    if (m.contact)
      ++c.touchdowns;
    else
      ++c.faults;
    if (m.contact && std::isfinite(m.error)) c.max_error = std::max(c.max_error, std::abs(m.error));
  });
  for (int leg = 1; leg <= kNumLegs; ++leg)
    subs_.on<leg_state_t>(leg_state_channel(leg), [this, leg](const leg_state_t& m, const std::string&) {
      sub_tick_[leg - 1] = m.tick;
      sub_[leg - 1] = m.sub_phase;
      foot_[leg - 1] = Vec3(m.foot_earth[0], m.foot_earth[1], m.foot_earth[2]);
    });
  subs_.on<body_state_t>("BODY_STATE", [this](const body_state_t& m, const std::string&) {
    body_tick_ = m.tick;
    body_ = Vec3(m.position[0], m.position[1], m.position[2]);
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
         ", \"min_energy_margin_tick\": " + std::to_string(min_esm_tick_) + "}";
}

}  // namespace asv
