// The non-default laws inside one supervisor tick (walk_laws.hpp).
#include "asv/walk_laws.hpp"

#include <cmath>

#include "asv/body_motion.hpp"
#include "asv/foothold_selection.hpp"

namespace asv {

void minmax_points(const PerLeg<LegReport>& legs, PerLeg<Vec3>& points, PerLeg<bool>& counts) {
  for (int i = 0; i < kNumLegs; ++i) {
    const FootState& st = legs[i].state;
    counts[i] = true;
    switch (st.sub) {
      case SubPhase::Support:  // where it stands: the heading cannot help it much (docs/reproduction.md)
        points[i] = st.foot_earth;
        counts[i] = false;
        break;
      case SubPhase::Transfer:
      case SubPhase::Placement:
        points[i] = st.foothold;
        break;
      case SubPhase::Liftoff:
        counts[i] = i >= 2;
        points[i] = i >= 2 ? legs[i - 2].state.old_foothold : st.foot_earth;
        break;
    }
  }
}

PerLeg<PeriodLawLeg> period_law_legs(const PerLeg<LegReport>& legs, const PerLeg<double>& phase, Gait gait,
                                     const BodyRates& rates, const Mat4& invh, const PerLeg<WorkingVolume>& cwv) {
  PerLeg<PeriodLawLeg> out;
  for (int i = 0; i < kNumLegs; ++i) {
    const FootState& st = legs[i].state;
    PeriodLawLeg& l = out[i];
    l.phase = phase[i];
    l.supporting = st.sub == SubPhase::Support;
    l.foot = transform_point(invh, st.foot_earth);
    if (l.supporting) continue;
    if (st.sub == SubPhase::Placement) {
      l.target = l.foot;  // going straight down where it is
    } else if (gait == Gait::Wave) {
      l.target = wave_touchdown_body(cwv[i], rates);  // recomputed every tick in the body frame
      l.target_body_fixed = true;
    } else if (st.sub != SubPhase::Liftoff) {
      l.target = transform_point(invh, st.foothold);
    } else if (i >= 2) {
      l.target = transform_point(invh, legs[i - 2].state.old_foothold);
    } else {
      l.target = ftl_front_foothold_body(i + 1, rates);  // chosen at the transfer start (ft_traj.c)
    }
  }
  return out;
}

}  // namespace asv
