// --period-law, --steering-law and --steering-centroid of asv_sim and asv_supervisor: they win over the scenario's keys
// period_law, steering_law and steering_centroid (docs/scenarios.md; the laws: docs/reproduction.md "The laws").
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "asv/scenario.hpp"

namespace asv {

struct LawOptions {
  std::string period_law, steering_law, steering_centroid;  // "": the scenario's
};

inline void add_law_options(CLI::App& app, LawOptions& o) {
  app.add_option("--period-law", o.period_law,
                 "listing (opt_period.c) or stability (the look-ahead law); default: the scenario's period_law")
      ->check(CLI::IsMember({"listing", "stability"}));
  app.add_option("--steering-law", o.steering_law,
                 "FTL steering: centroid (steering.c, eq. 3.4) or minmax; default: the scenario's steering_law")
      ->check(CLI::IsMember({"centroid", "minmax"}));
  app.add_option("--steering-centroid", o.steering_centroid,
                 "FTL: eq. 3.4's centroid, of the middle and rear footholds (steering.c) or of those feet "
                 "(docs/dynamics.md \"The FTL turn\"); default: the scenario's steering_centroid")
      ->check(CLI::IsMember({"footholds", "feet"}));
}

inline void apply_law_options(const LawOptions& o, PeriodLaw& period_law, SteeringLaw& steering_law) {
  if (!o.period_law.empty()) period_law = o.period_law == "stability" ? PeriodLaw::Stability : PeriodLaw::Listing;
  if (!o.steering_law.empty()) steering_law = o.steering_law == "minmax" ? SteeringLaw::Minmax : SteeringLaw::Centroid;
}
inline void apply_centroid_option(const LawOptions& o, SteeringCentroid& c) {
  if (!o.steering_centroid.empty())
    c = o.steering_centroid == "feet" ? SteeringCentroid::Feet : SteeringCentroid::Footholds;
}

}  // namespace asv
