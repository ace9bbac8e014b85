// The feet on a terrain, counted for a run's summary (docs/terrain.md "The controller on terrain"): the legs'
// probes (FOOTHOLD_PROBE) and touchdowns (TOUCHDOWN) per leg, and how far the supporting feet are from the true
// ground (GROUND_CONTACT, with each leg's sub-phase from LEG_STATE_n of the same tick), and the smallest energy
// stability margin (energy_stability.hpp) of the body's CG (BODY_STATE) over the supporting feet. An observer:
// asv_sim runs it.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>

#include "asv/lcm_glue.hpp"
#include "asv/types.hpp"

namespace asv {

struct FootholdLegCounts {
  int64_t probes = 0, not_found = 0;   // foothold searches, and those without an acceptable point
  int64_t touchdowns = 0, faults = 0;  // touchdowns by contact, touchdown faults
  double max_shift = 0.0;              // largest |chosen - nominal| [m]
  double max_error = 0.0;              // largest |touchdown z - expected z| [m]
};

class FootholdStats {
 public:
  explicit FootholdStats(TransportRef transport);
  const PerLeg<FootholdLegCounts>& legs() const { return legs_; }
  int64_t probes() const;
  // of the supporting feet (LEG_STATE_n sub-phase support), the largest |clearance| above or below the true ground,
  // over every tick [m], and the leg-ticks counted
  double max_support_clearance() const { return max_support_; }
  int64_t support_leg_ticks() const { return support_ticks_; }
  // the smallest normalised energy stability margin over the run [m] (+infinity before any tick), and its tick
  double min_energy_margin() const { return min_esm_; }
  int64_t min_energy_margin_tick() const { return min_esm_tick_; }
  std::string text() const;  // the summary's lines
  std::string json() const;  // {"probes": [6], "not_found": [6], ...}

 private:
  MessageCounters counters_;
  Subscriptions subs_;
  PerLeg<FootholdLegCounts> legs_{};
  PerLeg<int64_t> sub_tick_{};
  PerLeg<int8_t> sub_{};
  PerLeg<Vec3> foot_{};
  int64_t body_tick_ = -1;
  Vec3 body_ = Vec3::Zero();
  double min_esm_ = std::numeric_limits<double>::infinity();
  int64_t min_esm_tick_ = 0;
  double max_support_ = 0.0;
  int64_t support_ticks_ = 0;
};

}  // namespace asv
