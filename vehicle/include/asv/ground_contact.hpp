// The feet on the true terrain (docs/terrain.md "The true terrain in the plant"): GROUND_CONTACT, published by the
// vehicle after VEHICLE_STATE when the scenario has a "terrain", and a listener that keeps its figures for a run's
// summary (asv_sim, asv_vehicle).
#pragma once

#include <string>

#include "asv/ground_contact_t.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/terrain.hpp"
#include "asv/vehicle_model.hpp"

namespace asv {

ground_contact_t make_ground_contact(const VehicleSnapshot& s, const Terrain& terrain, int64_t tick, double t,
                                     int64_t utime);

// Subscribes GROUND_CONTACT and keeps the run's extremes.
class GroundContactStats {
 public:
  explicit GroundContactStats(TransportRef transport);
  int64_t messages() const { return messages_; }
  double max_penetration() const { return max_penetration_; }  // deepest foot below the ground [m]
  // the controller is not terrain-aware: it puts a supporting foot on z = 0. Of the feet at z <= 1 mm, the highest
  // above the true ground (a foot left hanging where the ground falls away) [m]
  double max_hang() const { return max_hang_; }
  int64_t contact_leg_ticks() const { return contact_; }
  int64_t below_leg_ticks() const { return below_; }  // leg-ticks with the foot more than 1 mm below the ground
  std::string text() const;                           // one summary line

 private:
  MessageCounters counters_;
  Subscriptions subs_;
  int64_t messages_ = 0, contact_ = 0, below_ = 0;
  double max_penetration_ = 0.0, max_hang_ = 0.0;
};

}  // namespace asv
