// The stability period law (period_law "stability"; docs/reproduction.md "The laws"). The listing's law
// (opt_period.c, optimal_period.hpp) divides the kinematic margin by the share of the support left,
// (tmin - 0.1)/(1 - phase/beta), so the period grows without bound toward the end of each support and
// then collapses, and it never looks at the static stability margin (docs/findings.md).
//
// This law looks ahead instead. For a candidate period T it plays the gait forward with the present
// body rates held (the planar motion of a rigid body: an earth-fixed point turns about the body's
// instantaneous centre of rotation), with every leg's phase advancing by tau / T, each supporting foot
// fixed on the ground until its support ends and each leg in the air landing on its planned touchdown
// point (a wave-gait touchdown point moves with the body until the foot's placement begins), up to the
// first time a leg that supports now would land again. At sample times, at every
// lift-off and just before every touchdown it takes
//   - the static stability margin of the body centre over the feet then in support, and
//   - how far each supporting foot lies inside its working volume (x and y),
// and the candidate is feasible when the first stays >= min_margin and the second >= volume_clearance
// throughout. The period is the largest feasible T in [min_period, max_period] (bisection: shorter
// periods mean shorter strides, so feasibility does not grow with T), so every support ends before the
// margin or the volume runs out. When even min_period is infeasible the law answers a period below
// min_period, so that decelerate.c slows the body, as the listing does, but from a prediction over the
// coming steps rather than from the last tick's margin. The period never exceeds max_period while the
// body moves (a body at rest keeps the standing period, LONG_TIME: the phases stop, as in the listing),
// and it may rise by at most a factor (1 + dt / rise_time) per tick (it may fall at once: shorter is
// safer), so that it does not swing from tick to tick.
#pragma once

#include "asv/types.hpp"
#include "asv/working_volume.hpp"

namespace asv {

struct StabilityPeriodConfig {
  double min_margin = 0.05;        // static stability margin kept over the look-ahead [m]
  double volume_clearance = 0.01;  // a supporting foot stays this far inside its volume (x, y) [m]
  double max_period = 4.0;         // the bound of the period while the body moves [s]
  double rise_time = 0.5;          // the period rises at most by a factor (1 + dt / rise_time) per tick [s]
  double standstill_speed = 0.01;  // below this (body speed, and yaw rate x HALFLENGTH) the body is at rest [m/s]
  int samples = 12;                // evenly spaced look-ahead samples, besides the lift-offs and touchdowns
  int bisections = 10;             // bisection steps on the period
};

// What the law knows of a leg: its phase and where its foot is or will be, in the body frame now.
struct PeriodLawLeg {
  double phase = 0.0;              // leg_phase.c (the direction's sign not applied)
  bool supporting = false;         // in support now
  Vec3 foot = Vec3::Zero();        // supporting: the foot now, body frame [m]
  Vec3 target = Vec3::Zero();      // in the air: the planned touchdown point, body frame now [m]
  bool target_body_fixed = false;  // the target moves with the body until the placement begins (the wave
                                   // gait's touchdown point, recomputed every tick in the body frame, which
                                   // the foot follows until ft_traj.c's BEGIN_PLACE_PHASE and then goes
                                   // straight down), else it is fixed on the ground (an FTL foothold, or a
                                   // foot already in placement)
};

struct StabilityPeriodResult {
  double period = thesis::kLongTime;  // unsigned period [s]; < min_period: infeasible, decelerate
  bool feasible = true;               // min_period (or the chosen period) keeps both margins
  double predicted_margin = 0.0;      // the look-ahead's smallest static margin at that period [m]
  double predicted_clearance = 0.0;   // ... and its smallest volume clearance of a supporting foot [m]
  double target_period = 0.0;         // the largest feasible period before the rise limit [s]
};

// The look-ahead's smallest static margin and volume clearance for period `period` [m]; `backward`: the
// phases run backwards (the backward wave direction).
struct LookAhead {
  double margin = 0.0, clearance = 0.0;
};
LookAhead look_ahead(const PerLeg<PeriodLawLeg>& legs, const BodyRates& rates, const PerLeg<WorkingVolume>& cwv,
                     double period, bool backward, const StabilityPeriodConfig& cfg, double beta = thesis::kBeta);

// Where an earth-fixed point at body-frame `p` is, in the body frame, after `tau` seconds of the planar
// rigid motion with body rates `rates` (x, y and yaw rate) [m].
Vec3 carried_point(const Vec3& p, const BodyRates& rates, double tau);

// One tick of the law. `previous_period`: the unsigned period in force in the last tick [s].
StabilityPeriodResult stability_period(const PerLeg<PeriodLawLeg>& legs, const BodyRates& rates,
                                       const PerLeg<WorkingVolume>& cwv, WaveDirection direction,
                                       double previous_period, double min_period, double dt,
                                       const StabilityPeriodConfig& cfg = {}, double beta = thesis::kBeta);

}  // namespace asv
