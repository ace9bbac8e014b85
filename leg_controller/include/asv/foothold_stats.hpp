// The feet on a terrain, counted for a run's summary (docs/terrain.md "The controller on terrain"): the legs'
// probes (FOOTHOLD_PROBE) and touchdowns (TOUCHDOWN) per leg, and how far the supporting feet are from the true
// ground (GROUND_CONTACT, with each leg's sub-phase from LEG_STATE_n of the same tick), and the smallest energy
// stability margin (energy_stability.hpp) of the body's CG (BODY_STATE) over the supporting feet; for the footholds
// experiment (docs/terrain.md "The footholds experiment") the followers' touchdowns against their leaders' abandoned
// footholds, the map cells the probes needed known, the distance walked and the largest slip. An observer: asv_sim
// runs it.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <set>
#include <string>
#include <utility>

#include "asv/lcm_glue.hpp"
#include "asv/types.hpp"

namespace asv {

struct FootholdLegCounts {
  int64_t probes = 0, not_found = 0;   // foothold searches, and those without an acceptable point
  int64_t touchdowns = 0, faults = 0;  // touchdowns by contact, touchdown faults
  double max_shift = 0.0;              // largest |chosen - nominal| [m]
  double max_error = 0.0;              // largest |touchdown z - expected z| [m]
  // follow-the-leader, legs 3..6: touchdowns checked against the foothold the leg ahead (leg - 2) abandoned, those
  // farther than kFollowerTolerance from it (search failures: the follower did not find its leader's foothold), and
  // the largest distance [m]; and the first steps, taken before the leg ahead ever lifted, into init.c's preset
  // oldfh (no leg stood there: not checked)
  int64_t follower_touchdowns = 0, search_failures = 0, preset_steps = 0;
  double max_follower_offset = 0.0;
};

// A follower's touchdown farther than this from its leader's abandoned foothold (3-D) is a search failure [m].
constexpr double kFollowerTolerance = 0.01;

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
  // the map cells (ElevationMapConfig's 0.1 m grid) inside the quality windows (FootholdSearchConfig's 5 x 5 cells)
  // of every probe's nominal and chosen points: the ground that had to be known for the footholds searched
  int64_t map_cells() const { return static_cast<int64_t>(cells_.size()); }
  int64_t search_failures() const;
  // the body's path over the ground (x, y of BODY_STATE, summed tick to tick) [m], and the time it took [s]
  double distance() const { return distance_; }
  double duration() const { return t_last_ - t_first_; }
  std::string text() const;  // the summary's lines
  std::string json() const;  // {"probes": [6], "not_found": [6], ...}

 private:
  MessageCounters counters_;
  Subscriptions subs_;
  PerLeg<FootholdLegCounts> legs_{};
  PerLeg<int64_t> sub_tick_{};
  PerLeg<int8_t> sub_{};
  PerLeg<Vec3> foot_{};
  PerLeg<bool> have_sub_{};
  PerLeg<Vec3> abandoned_{};  // where each foot last stood before it lifted (its foothold, abandoned)
  PerLeg<bool> have_abandoned_{};
  PerLeg<Vec3> follow_{};  // a follower's leader's abandoned foothold, taken at its first transfer tick
  PerLeg<bool> following_{};
  std::set<std::pair<int64_t, int64_t>> cells_;
  double distance_ = 0.0, t_first_ = 0.0, t_last_ = 0.0;
  bool have_body_ = false;
  int8_t gait_ = 0;  // BODY_STATE's gait (driver_command_t GAIT_*) of the last tick
  int64_t body_tick_ = -1;
  Vec3 body_ = Vec3::Zero();
  double min_esm_ = std::numeric_limits<double>::infinity();
  int64_t min_esm_tick_ = 0;
  double max_support_ = 0.0;
  int64_t support_ticks_ = 0;
};

}  // namespace asv
