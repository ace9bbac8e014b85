// The summary printed at the end of a run (./asv sim, and later ./asv up): distance, mean speed,
// yaw change, minimum stability margin, warnings, clamped commands.
#pragma once

#include <cstdint>
#include <string>

#include "asv/body_state_t.hpp"
#include "asv/dyn_group.hpp"
#include "asv/law_state_t.hpp"

namespace asv {

class RunSummary {
 public:
  void add(const body_state_t& b);
  // The laws' figures (LAW_STATE, only while a law other than the listing's is on): text() and json()
  // report them only when some came.
  void add_law(const law_state_t& l);
  std::string text(double wall_seconds) const;  // several lines, for a terminal
  std::string json() const;                     // the same figures as one JSON object

  int64_t ticks = 0;
  double sim_time = 0.0;
  double distance = 0.0;      // path length of the body centre in the ground plane [m]
  double net_distance = 0.0;  // straight-line displacement [m]
  double yaw_change = 0.0;    // final - initial yaw (unwrapped) [rad]
  double min_margin = 1e300;  // [m]
  int64_t min_margin_tick = 0;
  int64_t cwv_ticks = 0, decel_ticks = 0, unstable_ticks = 0;
  int64_t clamped = 0, rejected = 0;
  int64_t law_ticks = 0, excursion_ticks = 0;  // LAW_STATE ticks; those with a minmax excursion
  double max_excursion = 0.0, sum_excursion = 0.0, max_objective = 0.0;  // minmax [m], [m], share
  double min_predicted_margin = 1e300;                                   // stability [m]
  DynamicsSummary dyn;  // DYNAMICS (--dynamics): text() and json() report it only when some came

 private:
  bool have_ = false;
  double x0_ = 0, y0_ = 0, yaw0_ = 0, x_ = 0, y_ = 0;
};

}  // namespace asv
