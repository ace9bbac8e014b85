// The non-default laws inside one supervisor tick (walk_cycle.cpp calls these; docs/reproduction.md
// "The laws"): what each law needs gathered from the supervisor's copy of the legs.
#pragma once

#include "asv/minmax_steering.hpp"
#include "asv/stability_period.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {

// The points of the minmax law (minmax_steering.hpp): a foot in transfer or placement its foothold, a
// middle or rear foot in lift-off the foothold it will step into (oldfh of leg i-2); a supporting foot
// and a front foot in lift-off do not count.
void minmax_points(const PerLeg<LegReport>& legs, PerLeg<Vec3>& points, PerLeg<bool>& counts);

// The legs as the stability period law sees them (stability_period.hpp), in the body frame of `invh`.
// `phase`: the phases of the last tick; `rates`: this tick's (before deceleration).
PerLeg<PeriodLawLeg> period_law_legs(const PerLeg<LegReport>& legs, const PerLeg<double>& phase, Gait gait,
                                     const BodyRates& rates, const Mat4& invh, const PerLeg<WorkingVolume>& cwv);

}  // namespace asv
