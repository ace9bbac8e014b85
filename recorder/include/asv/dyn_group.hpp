// The trace's dyn group and the run summary's dynamics figures (docs/trace_format.md "The dyn group",
// docs/dynamics.md "Forces and the ZMP in the controller"), from DYNAMICS (dynamics_t) of the row's tick.
#pragma once

#include <cstdint>
#include <string>

#include "asv/dynamics_t.hpp"

namespace asv {

// ",dyn_zmp_x,...": the group's header, appended after every earlier group.
std::string dyn_header();
// One row's ",v,v,..." of the group.
void append_dyn_columns(std::string& row, const dynamics_t& d);

// Peaks and means over the DYNAMICS of a run.
struct DynamicsSummary {
  void add(const dynamics_t& d);
  std::string text() const;                        // one line for the terminal summary (empty without ticks)
  void to_json(void* nlohmann_json_object) const;  // adds the dyn_* figures to the summary's JSON object

  int64_t ticks = 0, infeasible_ticks = 0;
  double max_foot_force = 0.0;  // |f| of a foot [N]
  int64_t max_foot_force_tick = 0;
  double max_f_d1 = 0.0, max_f_d2 = 0.0, max_tau_theta = 0.0;  // |F_d1|, |F_d2| [N], |tau_theta| [N m]
  double sum_power_signed = 0.0, sum_power_positive = 0.0, sum_power_absolute = 0.0;  // [W], over the ticks
  double max_power_positive = 0.0, max_power_absolute = 0.0;                          // [W]
  double min_zmp_margin = 1e300;                                                      // [m]
  int64_t min_zmp_margin_tick = 0;
  double max_friction = 0.0;  // the largest friction coefficient a foot needed
};

}  // namespace asv
