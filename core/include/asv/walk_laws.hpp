// The non-default laws inside one supervisor tick (walk_cycle.cpp calls these; docs/reproduction.md
// "The laws"): what each law needs gathered from the supervisor's copy of the legs.
#pragma once

#include "asv/minmax_steering.hpp"
#include "asv/stability_period.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {

// The points of the minmax law (minmax_steering.hpp): a supporting foot where it stands, a foot in
// transfer or placement its foothold, a middle or rear foot in lift-off the foothold it will step into
// (oldfh of leg i-2); a front foot in lift-off does not count.
void minmax_points(const PerLeg<LegReport>& legs, PerLeg<Vec3>& points, PerLeg<bool>& counts);

// The legs as the stability period law sees them (stability_period.hpp), in the body frame of `invh`.
// `phase`: the phases of the last tick; `rates`: this tick's (before deceleration).
PerLeg<PeriodLawLeg> period_law_legs(const PerLeg<LegReport>& legs, const PerLeg<double>& phase, Gait gait,
                                     const BodyRates& rates, const Mat4& invh, const PerLeg<WorkingVolume>& cwv);

// The minmax law's front footholds: for a front leg whose transfer begins this tick (its phase is in
// transfer, its last state was not), the foothold it is to take, into follow_target (else NaN, and
// the leg chooses its own, ft_traj.c). Returns the bits of the legs given one (leg 1: bit 0).
int minmax_front_targets(const SupervisorTick& tick, const PerLeg<LegReport>& legs, const PerLeg<double>& rel,
                         const PerLeg<WorkingVolume>& cwv, double beta, PerLeg<Vec3>& follow_target);

}  // namespace asv
