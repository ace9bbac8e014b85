// --decel-law, --stability and --zmp-margin-min of asv_sim and asv_supervisor: they win over the scenario's keys
// decel_law, stability and zmp_margin_min (docs/scenarios.md; the law: docs/dynamics.md "A ZMP-aware deceleration").
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "asv/zmp_limit.hpp"

namespace asv {

struct ZmpOptions {
  std::string decel_law, stability;  // "": the scenario's
  double margin_min = -1.0;          // < 0: the scenario's
};

inline void add_zmp_options(CLI::App& app, ZmpOptions& o) {
  app.add_option("--decel-law", o.decel_law,
                 "factors (decelerate.c) or zmp (the deceleration limited by the ZMP margin); default: the "
                 "scenario's decel_law")
      ->check(CLI::IsMember({"factors", "zmp"}));
  app.add_option("--stability", o.stability,
                 "static (the margin of the CG's projection) or zmp (every tick's acceleration limited by the ZMP "
                 "margin); default: the scenario's stability")
      ->check(CLI::IsMember({"static", "zmp"}));
  app.add_option("--zmp-margin-min", o.margin_min,
                 "the least ZMP margin [m] the zmp laws keep, >= 0 and < 1; default: the scenario's zmp_margin_min "
                 "(0.05)")
      ->check(CLI::Range(0.0, 0.999999));
}

inline void apply_zmp_options(const ZmpOptions& o, ZmpLaw& law) {
  if (!o.decel_law.empty()) law.decel_law = o.decel_law == "zmp" ? DecelLaw::Zmp : DecelLaw::Factors;
  if (!o.stability.empty()) law.stability = o.stability == "zmp" ? StabilityCheck::Zmp : StabilityCheck::Static;
  if (o.margin_min >= 0.0) law.margin_min = o.margin_min;
}

}  // namespace asv
