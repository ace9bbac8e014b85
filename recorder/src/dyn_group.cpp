// The dyn group of the trace and the dynamics figures of the run summary (dyn_group.hpp).
#include "asv/dyn_group.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "asv/number_text.hpp"

namespace asv {

std::string dyn_header() {
  std::string h =
      ",dyn_zmp_x,dyn_zmp_y,dyn_zmp_margin,dyn_power,dyn_power_positive,dyn_power_absolute,dyn_feasible,"
      "dyn_max_friction";
  for (int i = 1; i <= 6; ++i)
    for (const char* c : {"fx", "fy", "fz"}) h += ",dyn_leg" + std::to_string(i) + "_" + c;
  return h;
}

void append_dyn_columns(std::string& r, const dynamics_t& d) {
  const auto num = [&r](double v) {
    r += ',';
    append_number(r, v);
  };
  num(d.zmp[0]);
  num(d.zmp[1]);
  num(d.zmp_margin);
  num(d.power_signed);
  num(d.power_positive);
  num(d.power_absolute);
  r += d.feasible ? ",1" : ",0";
  num(d.max_friction);
  for (const auto& f : d.foot_force)
    for (double v : f) num(v);
}

void DynamicsSummary::add(const dynamics_t& d) {
  ++ticks;
  if (!d.feasible) ++infeasible_ticks;
  for (int i = 0; i < 6; ++i) {
    const double f = std::sqrt(d.foot_force[i][0] * d.foot_force[i][0] + d.foot_force[i][1] * d.foot_force[i][1] +
                               d.foot_force[i][2] * d.foot_force[i][2]);
    if (f > max_foot_force) max_foot_force = f, max_foot_force_tick = d.tick;
    max_f_d1 = std::max(max_f_d1, std::abs(d.actuator_force[i][0]));
    max_f_d2 = std::max(max_f_d2, std::abs(d.actuator_force[i][1]));
    max_tau_theta = std::max(max_tau_theta, std::abs(d.actuator_force[i][2]));
  }
  sum_power_signed += d.power_signed;
  sum_power_positive += d.power_positive;
  sum_power_absolute += d.power_absolute;
  max_power_positive = std::max(max_power_positive, d.power_positive);
  max_power_absolute = std::max(max_power_absolute, d.power_absolute);
  if (d.zmp_margin < min_zmp_margin) min_zmp_margin = d.zmp_margin, min_zmp_margin_tick = d.tick;
  if (std::isfinite(d.max_friction)) max_friction = std::max(max_friction, d.max_friction);
}

std::string DynamicsSummary::text() const {
  if (!ticks) return "";
  char b[512];
  const double n = static_cast<double>(ticks);
  std::snprintf(b, sizeof b,
                "  dynamics: peak foot force %.0f N (tick %lld), peak F_d1 %.0f N, F_d2 %.0f N, tau_theta %.0f N m; "
                "power mean %.0f W signed, %.0f W positive, %.0f W absolute (peak %.0f W); ZMP margin min %.3f m "
                "(tick %lld), infeasible %lld ticks; friction needed up to %.3f\n",
                max_foot_force, static_cast<long long>(max_foot_force_tick), max_f_d1, max_f_d2, max_tau_theta,
                sum_power_signed / n, sum_power_positive / n, sum_power_absolute / n, max_power_absolute,
                min_zmp_margin, static_cast<long long>(min_zmp_margin_tick), static_cast<long long>(infeasible_ticks),
                max_friction);
  return b;
}

void DynamicsSummary::to_json(void* object) const {
  if (!ticks) return;
  nlohmann::json& j = *static_cast<nlohmann::json*>(object);
  const double n = static_cast<double>(ticks);
  const auto finite = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  j["dyn_ticks"] = ticks;
  j["dyn_peak_foot_force_n"] = max_foot_force;
  j["dyn_peak_foot_force_tick"] = max_foot_force_tick;
  j["dyn_peak_f_d1_n"] = max_f_d1;
  j["dyn_peak_f_d2_n"] = max_f_d2;
  j["dyn_peak_tau_theta_nm"] = max_tau_theta;
  j["dyn_mean_power_signed_w"] = sum_power_signed / n;
  j["dyn_mean_power_positive_w"] = sum_power_positive / n;
  j["dyn_mean_power_absolute_w"] = sum_power_absolute / n;
  j["dyn_peak_power_positive_w"] = max_power_positive;
  j["dyn_peak_power_absolute_w"] = max_power_absolute;
  j["dyn_min_zmp_margin_m"] = finite(min_zmp_margin);
  j["dyn_min_zmp_margin_tick"] = min_zmp_margin_tick;
  j["dyn_infeasible_ticks"] = infeasible_ticks;
  j["dyn_max_friction"] = max_friction;
}

}  // namespace asv
