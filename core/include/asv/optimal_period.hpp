// Optimal period with forward/backward wave direction (opt_period.c; thesis IV.D, Lee pp. 63-69):
// for each supporting leg the temporal kinematic margin (time until its foot leaves the constrained
// working volume) gives a support period; the minimum over the supporting legs is the period.
#pragma once

#include "asv/types.hpp"
#include "asv/working_volume.hpp"

namespace asv {

struct OptimalPeriod {
  double period;            // the listing's period for `direction` [s] (below 0.1 s of margin it is
                            // negative: "too short", decelerate.c then sets min_period)
  WaveDirection direction;  // the direction in force after this tick
  double tmin;              // the running minimum temporal margin after the last supporting leg [s]
};

// Foot velocity in the body frame of a foot fixed on the ground: -(v + w x r)
Vec3 support_foot_velocity(const BodyRates& rates, const Vec3& foot_body);

// Time until a point moving with `velocity` from `p` leaves `box` along any axis (LONG_TIME if never)
double time_to_leave(const WorkingVolume& box, const Vec3& p, const Vec3& velocity);

// The period the phases run with: the backward direction runs them backwards (negative period,
// docs/ocr_readings.md #1). Apply after deceleration.
double signed_period(double period, WaveDirection direction);

OptimalPeriod optimal_period(const PerLeg<double>& phase, const PerLeg<Vec3>& foot_body, const PerLeg<SubPhase>& sub,
                             const BodyRates& rates, const PerLeg<WorkingVolume>& cwv, WaveDirection previous,
                             double beta = thesis::kBeta);

}  // namespace asv
