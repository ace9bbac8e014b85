// The stability period law (stability_period.hpp; docs/reproduction.md "The laws").
#include "asv/stability_period.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "asv/leg_phase.hpp"
#include "asv/stability.hpp"

namespace asv {

Vec3 carried_point(const Vec3& p, const BodyRates& rates, double tau) {
  // In the body frame an earth-fixed point moves as dp/dt = -(v + w x p) (opt_period.c's foot velocity).
  // In the plane, with constant v and yaw rate w, it turns by -w tau about the instantaneous centre
  // c = (-v_y, v_x) / w, or, for w = 0, moves by -v tau.
  const double vx = rates.trans.x(), vy = rates.trans.y(), w = rates.rot.z();
  if (std::abs(w) * tau < 1e-9) return Vec3(p.x() - vx * tau, p.y() - vy * tau, p.z());
  const double cx = -vy / w, cy = vx / w;
  const double a = -w * tau, ca = std::cos(a), sa = std::sin(a);
  const double dx = p.x() - cx, dy = p.y() - cy;
  return Vec3(cx + ca * dx - sa * dy, cy + sa * dx + ca * dy, p.z());
}

namespace {

constexpr double kSimultaneous = 1e-6;  // [s]

// The share of its cycle a leg has done, run forwards: support while u < beta, in the air up to 1.
double forward_progress(double phase, bool backward, double beta) {
  return backward ? modulus_one(beta - phase) : phase;
}

double clearance_of(const WorkingVolume& v, const Vec3& q) {
  return std::min({q.x() - v.x.min, v.x.max - q.x(), q.y() - v.y.min, v.y.max - q.y()});
}

}  // namespace

LookAhead look_ahead(const PerLeg<PeriodLawLeg>& legs, const BodyRates& rates, const PerLeg<WorkingVolume>& cwv,
                     double period, bool backward, const StabilityPeriodConfig& cfg, double beta) {
  const double t = period;
  // per leg: [on, off) of its support within the look-ahead, and where its foot is in it
  PerLeg<double> on{}, off{};
  double horizon = thesis::kLongTime;
  bool any_support = false;
  for (int i = 0; i < kNumLegs; ++i) {
    const PeriodLawLeg& l = legs[i];
    const double u = forward_progress(l.phase, backward, beta);
    if (l.supporting) {
      const double rest = u < beta ? (beta - u) * t : 0.0;  // a leg still reported in support past beta lifts now
      on[i] = 0.0;
      off[i] = rest;
      horizon = std::min(horizon, rest + (1.0 - beta) * t);  // before it lands again
      any_support = true;
    } else {
      // a touchdown at the same time as a lift-off (the tripods swap in one tick) counts first: landings are
      // taken kSimultaneous early, so that rounding never opens a gap with no foot on the ground
      const double land = u >= beta ? (1.0 - u) * t : 0.0;
      on[i] = std::max(0.0, land - kSimultaneous);
      off[i] = land + beta * t;
    }
  }
  if (!any_support) horizon = t;

  // a body-fixed target is left when the placement begins (ft_traj.c: BEGIN_PLACE_PHASE of the transfer)
  const double place = (1.0 - thesis::kBeginPlacePhase) * (1.0 - beta) * t;
  std::vector<double> times;
  times.reserve(static_cast<std::size_t>(cfg.samples) + 2 * kNumLegs);
  // (0, horizon): at the horizon itself a leg that supports now would land again, which is not modelled
  for (int k = 1; k <= cfg.samples; ++k)
    times.push_back(horizon * k / cfg.samples * (k == cfg.samples ? 1.0 - 1e-9 : 1.0));
  for (int i = 0; i < kNumLegs; ++i) {
    if (off[i] > 0.0 && off[i] < horizon - kSimultaneous) times.push_back(off[i]);  // just after a lift-off
    if (on[i] > 1e-6 && on[i] <= horizon) times.push_back(on[i] * (1.0 - 1e-9));    // just before a touchdown
  }

  LookAhead out{1e300, 1e300};
  std::vector<Eigen::Vector2d> feet;
  for (double tau : times) {
    feet.clear();
    for (int i = 0; i < kNumLegs; ++i) {
      if (!(tau >= on[i] && tau < off[i])) continue;
      const PeriodLawLeg& l = legs[i];
      Vec3 q;
      if (l.supporting)
        q = carried_point(l.foot, rates, tau);
      else
        q = l.target_body_fixed ? carried_point(l.target, rates, std::max(0.0, tau - on[i] - kSimultaneous + place))
                                : carried_point(l.target, rates, tau);
      feet.emplace_back(q.x(), q.y());
      out.clearance = std::min(out.clearance, clearance_of(cwv[i], q));
    }
    out.margin = std::min(out.margin, stability_margin(Eigen::Vector2d::Zero(), feet));
  }
  return out;
}

StabilityPeriodResult stability_period(const PerLeg<PeriodLawLeg>& legs, const BodyRates& rates,
                                       const PerLeg<WorkingVolume>& cwv, WaveDirection direction,
                                       double previous_period, double min_period, double dt,
                                       const StabilityPeriodConfig& cfg, double beta) {
  StabilityPeriodResult r;
  const bool backward = direction == WaveDirection::Backward;
  const double speed = std::hypot(rates.trans.x(), rates.trans.y());
  if (speed < cfg.standstill_speed && std::abs(rates.rot.z()) * thesis::kHalfLength < cfg.standstill_speed) {
    // at rest: the standing period (the phases stop), as the listing's law gives at rest
    const LookAhead la = look_ahead(legs, rates, cwv, cfg.max_period, backward, cfg, beta);
    r.period = r.target_period = thesis::kLongTime;
    r.predicted_margin = la.margin;
    r.predicted_clearance = la.clearance;
    return r;
  }
  auto score = [&](double t, LookAhead& la) {
    la = look_ahead(legs, rates, cwv, t, backward, cfg, beta);
    return std::min(la.margin - cfg.min_margin, la.clearance - cfg.volume_clearance);
  };
  const double hi_bound = std::max(cfg.max_period, min_period);
  LookAhead la_lo, la_hi;
  double target;
  if (score(hi_bound, la_hi) >= 0.0) {
    target = hi_bound;
  } else if (score(min_period, la_lo) < 0.0) {
    // no period from min_period up keeps both margins: decelerate (decelerate.c)
    r.period = 0.0;
    r.target_period = 0.0;
    r.feasible = false;
    r.predicted_margin = la_lo.margin;
    r.predicted_clearance = la_lo.clearance;
    return r;
  } else {
    double lo = min_period, hi = hi_bound;
    for (int k = 0; k < cfg.bisections; ++k) {
      const double mid = 0.5 * (lo + hi);
      LookAhead la;
      if (score(mid, la) >= 0.0)
        lo = mid;
      else
        hi = mid;
    }
    target = lo;
  }
  r.target_period = target;
  // the rise limit (a previous standing or infeasible period does not limit)
  double period = target;
  if (previous_period >= min_period && previous_period < thesis::kStandingPeriod)
    period = std::min(target, previous_period * (1.0 + dt / cfg.rise_time));
  r.period = period;
  const LookAhead la = look_ahead(legs, rates, cwv, period, backward, cfg, beta);
  r.predicted_margin = la.margin;
  r.predicted_clearance = la.clearance;
  return r;
}

}  // namespace asv
