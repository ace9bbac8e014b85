// opt_period.c. Readings of docs/conventions.md: foot velocity -(v + w x r) (L2726); tmin is a running minimum over
// all supporting legs (L2716); a foot outside its volume sets tmin = 0.1; the missing operator in
// the direction choice (L2843) is '<'. Reading beyond docs/conventions.md (docs/ocr_readings.md #1): the backward
// direction runs the phases with a negative period (signed_period), so that leg_phase.c runs them
// backwards and ft_traj.c's `period < 0` branch and ABS(period) apply, as the listing expects.
#include "asv/optimal_period.hpp"

#include <cmath>

namespace asv {

Vec3 support_foot_velocity(const BodyRates& r, const Vec3& p) { return -(r.trans + r.rot.cross(p)); }

namespace {
double axis_time(double p, double v, double lo, double hi) {
  if (v > 0.0) return (hi - p) / v;
  if (v < 0.0) return (p - lo) / -v;
  return thesis::kLongTime;
}
}  // namespace

double time_to_leave(const WorkingVolume& box, const Vec3& p, const Vec3& v) {
  double t = axis_time(p.x(), v.x(), box.x.min, box.x.max);
  t = std::min(t, axis_time(p.y(), v.y(), box.y.min, box.y.max));
  t = std::min(t, axis_time(p.z(), v.z(), box.z.min, box.z.max));
  return t;
}

OptimalPeriod optimal_period(const PerLeg<double>& phase, const PerLeg<Vec3>& foot, const PerLeg<SubPhase>& sub,
                             const BodyRates& rates, const PerLeg<WorkingVolume>& cwv, WaveDirection previous,
                             double beta) {
  using thesis::kLongTime;
  using thesis::kTminMargin;
  double tmin = kLongTime;
  double min_fs = kLongTime, min_bs = kLongTime;
  for (int i = 0; i < kNumLegs; ++i) {
    if (sub[i] != SubPhase::Support) continue;
    if (!cwv[i].contains(foot[i])) {
      tmin = kTminMargin;  // listing: a foot outside its volume sets tmin = 0.1
    } else {
      tmin = std::min(tmin, time_to_leave(cwv[i], foot[i], support_foot_velocity(rates, foot[i])));
    }
    const double fs_phase = phase[i] / beta;           // share of the support done, forward
    const double bs_phase = (beta - phase[i]) / beta;  // share done, backward
    // docs/conventions.md: the support-duration formula is used as the cycle period ("listing" period law)
    const double fs_period = (tmin - kTminMargin) / (1.0 - fs_phase);
    const double bs_period = (tmin - kTminMargin) / (1.0 - bs_phase);
    min_fs = std::min(min_fs, fs_period);
    min_bs = std::min(min_bs, bs_period);
  }
  // Gait direction changes only at low speed (OUTER_LIMIT), when clearly moving (INNER_LIMIT).
  WaveDirection dir = previous;
  const double speed = std::hypot(rates.trans.x(), rates.trans.y());
  if (speed < thesis::kOuterLimit && rates.trans.x() > thesis::kInnerLimit) {
    dir = WaveDirection::Forward;
  } else if (speed < thesis::kOuterLimit && rates.trans.x() < -thesis::kInnerLimit) {
    dir = WaveDirection::Backward;
  }
  return OptimalPeriod{dir == WaveDirection::Forward ? min_fs : min_bs, dir, tmin};
}

double signed_period(double period, WaveDirection direction) {
  return direction == WaveDirection::Backward ? -period : period;
}

}  // namespace asv
