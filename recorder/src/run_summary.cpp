#include "asv/run_summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

namespace asv {

void RunSummary::add(const body_state_t& b) {
  if (!have_) {
    // the pose before the first tick is the initial one of init.c: x = y = yaw = 0
    have_ = true;
    x0_ = x_ = 0.0, y0_ = y_ = 0.0, yaw0_ = 0.0;
  }
  distance += std::hypot(b.position[0] - x_, b.position[1] - y_);
  x_ = b.position[0], y_ = b.position[1];
  net_distance = std::hypot(x_ - x0_, y_ - y0_);
  yaw_change = b.euler[2] - yaw0_;
  ++ticks;
  sim_time = b.t;
  if (b.stability_margin < min_margin) {
    min_margin = b.stability_margin;
    min_margin_tick = b.tick;
  }
  if (b.warnings & body_state_t::WARN_OUTSIDE_CWV) ++cwv_ticks;
  if (b.warnings & body_state_t::WARN_DECELERATION) ++decel_ticks;
  if (b.warnings & body_state_t::WARN_UNSTABLE) ++unstable_ticks;
  clamped = b.clamped_commands;
  rejected = b.rejected_commands;
}

void RunSummary::add_law(const law_state_t& l) {
  ++law_ticks;
  if (std::isfinite(l.max_excursion)) {
    ++excursion_ticks;
    sum_excursion += l.max_excursion;
    max_excursion = std::max(max_excursion, l.max_excursion);
    max_objective = std::max(max_objective, l.objective);
  }
  if (std::isfinite(l.predicted_margin)) min_predicted_margin = std::min(min_predicted_margin, l.predicted_margin);
}

std::string RunSummary::text(double wall) const {
  char buf[1024];
  const double speed = sim_time > 0 ? distance / sim_time : 0.0;
  std::snprintf(buf, sizeof buf,
                "summary: %lld ticks, %.3f s simulated in %.2f s wall (%.0f ticks/s)\n"
                "  distance %.3f m (net %.3f m), mean speed %.3f m/s, yaw change %.4f rad (%.2f deg)\n"
                "  stability margin: min %.3f m at tick %lld%s\n"
                "  warnings: outside CWV %lld ticks, deceleration %lld ticks; commands clamped %lld, rejected %lld\n",
                static_cast<long long>(ticks), sim_time, wall, wall > 0 ? ticks / wall : 0.0, distance, net_distance,
                speed, yaw_change, yaw_change * 180.0 / M_PI, ticks ? min_margin : 0.0,
                static_cast<long long>(min_margin_tick), unstable_ticks ? " (UNSTABLE ticks present)" : "",
                static_cast<long long>(cwv_ticks), static_cast<long long>(decel_ticks), static_cast<long long>(clamped),
                static_cast<long long>(rejected));
  std::string out = buf;
  if (law_ticks) {
    char lb[256];
    std::snprintf(lb, sizeof lb,
                  "  laws: largest excursion %.3f m (mean %.3f m, %.2f of a half-width), "
                  "look-ahead margin min %.3f m\n",
                  max_excursion, excursion_ticks ? sum_excursion / excursion_ticks : 0.0, max_objective,
                  min_predicted_margin < 1e299 ? min_predicted_margin : 0.0);
    out += lb;
  }
  out += dyn.text();
  return out;
}

std::string RunSummary::json() const {
  nlohmann::json j;
  j["ticks"] = ticks;
  j["sim_time_s"] = sim_time;
  j["distance_m"] = distance;
  j["net_distance_m"] = net_distance;
  j["mean_speed_mps"] = sim_time > 0 ? distance / sim_time : 0.0;
  j["yaw_change_rad"] = yaw_change;
  j["min_stability_margin_m"] = ticks ? min_margin : 0.0;
  j["min_stability_margin_tick"] = min_margin_tick;
  j["outside_cwv_ticks"] = cwv_ticks;
  j["deceleration_ticks"] = decel_ticks;
  j["unstable_ticks"] = unstable_ticks;
  j["clamped_commands"] = clamped;
  j["rejected_commands"] = rejected;
  if (law_ticks) {
    j["law_ticks"] = law_ticks;
    j["law_max_excursion_m"] = excursion_ticks ? nlohmann::json(max_excursion) : nlohmann::json(nullptr);
    j["law_mean_excursion_m"] =
        excursion_ticks ? nlohmann::json(sum_excursion / excursion_ticks) : nlohmann::json(nullptr);
    j["law_max_objective"] = excursion_ticks ? nlohmann::json(max_objective) : nlohmann::json(nullptr);
    j["law_min_predicted_margin_m"] =
        min_predicted_margin < 1e299 ? nlohmann::json(min_predicted_margin) : nlohmann::json(nullptr);
  }
  dyn.to_json(&j);
  return j.dump();
}

}  // namespace asv
