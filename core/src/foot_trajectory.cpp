// ft_traj.c: foot_trajectory, lift_trajectory, transfer_trajectory, placement_trajectory,
// support_trajectory. The listing's first-entry flags (liftoff_flag, transfer_flag, place_flag)
// are exactly "the previous tick was in another sub-phase", so they are derived from `sub`.
#include "asv/foot_trajectory.hpp"

#include <algorithm>
#include <cmath>

#include "asv/body_motion.hpp"
#include "asv/foothold_selection.hpp"
#include "asv/leg_phase.hpp"

namespace asv {

FootState initial_foot_state(int leg) {
  const WorkingVolume cwv = constrained_working_volume(leg);
  const int i = leg - 1;
  FootState s;
  // init.c: + LENGTH/12 for legs 1, 4, 5 and - for legs 2, 3, 6
  const double sign = (i == 0 || i == 3 || i == 4) ? 1.0 : -1.0;
  s.foothold = Vec3(cwv.x.center + sign * thesis::kLength / 12.0, cwv.y.center, 0.0);
  s.old_foothold = Vec3(s.foothold.x() - thesis::kLength / 3.0, cwv.y.center, 0.0);
  s.foot_earth = s.foothold;
  s.foot_body = cwv.center();
  s.target = s.foot_earth;
  s.sub = SubPhase::Support;
  return s;
}

// Move `value` toward `target` by dt / remaining, or snap in the last increment (listing rule).
double approach(double value, double target, double dt, double remaining) {
  if (dt < remaining) return value + (target - value) * dt / remaining;
  return target;
}

double min_jerk(double s) {
  if (!(s > 0.0)) return 0.0;
  if (s >= 1.0) return 1.0;
  return s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
}

double min_jerk_share(double s0, double s1) {
  const double m0 = min_jerk(s0);
  if (s1 >= 1.0 || m0 >= 1.0) return 1.0;
  return (min_jerk(s1) - m0) / (1.0 - m0);
}

const char* to_string(SwingProfile p) { return p == SwingProfile::Smooth ? "smooth" : "listing"; }

namespace {
// lift_trajectory's target, set at the first lift-off tick: FOOTLIFTHEIGHT above where the foot stands
Vec3 lift_target(const FootState& s) {
  return Vec3(s.foot_earth.x(), s.foot_earth.y(), s.foot_earth.z() + thesis::kFootLiftHeight);
}
}  // namespace

void liftoff_step(FootState& s, bool first, double trans_time, double transfer_phase, double dt) {
  if (first) s.target = lift_target(s);
  const double lift_time = trans_time * (thesis::kEndLiftPhase - transfer_phase);
  s.foot_earth.z() = approach(s.foot_earth.z(), s.target.z(), dt, lift_time);
}

namespace {

// transfer_trajectory's target: FTL sets fh once, at the first transfer tick; the wave gait a new touchdown point
// every tick
void transfer_target(int leg, FootState& s, bool first, const FootTickInput& in) {
  if (in.gait == Gait::Ftl) {
    if (first && !stands_on_foothold(s)) {
      // the step a containment interrupted (the foot was put down short of fh): it goes on
      // to the same fh, and oldfh stays the foothold the leg really left (fault tolerance)
      s.target = s.foothold;
    } else if (first) {
      s.old_foothold = s.foothold;
      if (is_front(leg)) {
        s.foothold = transform_point(in.h, ftl_front_foothold_body(leg, in.rates));
      } else {
        s.foothold = in.follow_target;  // oldfh[i-2]: where the leg ahead last stood
      }
      s.target = s.foothold;
    }
  } else {
    s.target = transform_point(in.h, wave_touchdown_body(in.cwv, in.rates));
  }
}

// The smooth swing (SwingProfile::Smooth; docs/dynamics.md "A smooth swing"): the listing's sub-phases, targets and
// footholds, another path between them. Height: h(u) = ground + FOOTLIFTHEIGHT sin^2(pi u) at the transfer phase u
// after this tick; a foot off that curve (a rebuilt or resumed leg, a period that changed) has its offset from it
// taken away along a minimum-jerk share of what is left, so the height never jumps. Over the ground: from the end of
// the lift to touchdown toward the target by min_jerk_share (a moving wave target is followed as approach() follows
// it); it stays where it lifted during the lift, and a foot that goes from lift-off straight into placement (the wave
// gait's direction reversed) is placed where it is, as in the listing.
void smooth_swing_step(int leg, FootState& s, const FootState& prev, const FootTickInput& in, double trans_time,
                       double u0) {
  using thesis::kEndLiftPhase;
  using thesis::kFootLiftHeight;
  const bool first = s.sub != prev.sub;
  const double u1 = u0 + in.dt / trans_time;
  auto height = [&](double u) {
    const double b = std::sin(M_PI * std::clamp(u, 0.0, 1.0));
    return in.ground_z + kFootLiftHeight * b * b;
  };
  switch (s.sub) {
    case SubPhase::Liftoff:
      if (first) s.target = lift_target(s);
      break;
    case SubPhase::Transfer:
      transfer_target(leg, s, first, in);
      break;
    case SubPhase::Placement:
      if (first && prev.sub == SubPhase::Transfer) {
        s.target.z() = in.ground_z;  // on to the transfer's target, down to the ground
      } else if (first) {
        s.target = Vec3(s.foot_earth.x(), s.foot_earth.y(), in.ground_z);
      }
      break;
    case SubPhase::Support:
      return;
  }
  if (s.sub != SubPhase::Liftoff) {
    const double w =
        min_jerk_share((u0 - kEndLiftPhase) / (1.0 - kEndLiftPhase), (u1 - kEndLiftPhase) / (1.0 - kEndLiftPhase));
    s.foot_earth.x() += (s.target.x() - s.foot_earth.x()) * w;
    s.foot_earth.y() += (s.target.y() - s.foot_earth.y()) * w;
  }
  const double offset = s.foot_earth.z() - height(u0);
  s.foot_earth.z() = height(u1) + offset * (1.0 - min_jerk_share(u0, u1));
}

}  // namespace

FootState foot_trajectory(int leg, const FootState& prev, const FootTickInput& in) {
  using thesis::kBeginPlacePhase;
  using thesis::kFootLiftHeight;
  FootState s = prev;
  const double trans_time = (1.0 - in.beta) * std::abs(in.period);
  const SubPhaseOf sp = sub_phase_of(in.phase, in.period, in.beta);
  const bool first = sp.sub != prev.sub;
  const double tp = sp.transfer_phase;
  s.sub = sp.sub;
  if (in.swing == SwingProfile::Smooth) {
    smooth_swing_step(leg, s, prev, in, trans_time, tp);
    s.foot_body = transform_point(in.invh, s.foot_earth);
    return s;
  }

  switch (sp.sub) {
    case SubPhase::Support:
      // the foot is kept stationary on the ground (no slip)
      break;
    case SubPhase::Liftoff:
      liftoff_step(s, first, trans_time, tp, in.dt);
      break;
    case SubPhase::Transfer: {
      transfer_target(leg, s, first, in);
      const double trans_fwd_time = trans_time * (kBeginPlacePhase - tp);
      s.foot_earth.x() = approach(s.foot_earth.x(), s.target.x(), in.dt, trans_fwd_time);
      s.foot_earth.y() = approach(s.foot_earth.y(), s.target.y(), in.dt, trans_fwd_time);
      // z unchanged: level-ground assumption of the listing
      break;
    }
    case SubPhase::Placement: {
      // L3363: FOOTLIFTHEIGHT below where placement starts, but never below the ground (a foot
      // caught early in its lift by a change of wave direction; docs/ocr_readings.md #13)
      if (first)
        s.target = Vec3(s.foot_earth.x(), s.foot_earth.y(), std::max(s.foot_earth.z() - kFootLiftHeight, in.ground_z));
      const double place_time = trans_time * (1.0 - tp);
      s.foot_earth.z() = approach(s.foot_earth.z(), s.target.z(), in.dt, place_time);
      break;
    }
  }
  s.foot_body = transform_point(in.invh, s.foot_earth);
  return s;
}

bool stands_on_foothold(const FootState& s) {
  return (s.foot_earth - s.foothold).head<2>().norm() <= kOnFootholdTolerance;
}

double hold_placement_speed(double period, double beta) {
  const double t = std::clamp(std::abs(period), thesis::kDefaultMinPeriod, 10.0);
  return thesis::kFootLiftHeight / ((1.0 - thesis::kBeginPlacePhase) * (1.0 - beta) * t);
}

FootState hold_trajectory(const FootState& prev, const FootTickInput& in, double speed) {
  FootState s = prev;
  if (prev.sub == SubPhase::Support) {
    s.foot_body = transform_point(in.invh, s.foot_earth);  // the foot stays where it stands
    return s;
  }
  // straight down from where it is: x, y stay in the earth frame (no scuffing near the ground
  // while the body still moves), z goes down at the placement speed
  Vec3 earth = prev.foot_earth;
  earth.z() -= speed * in.dt;
  if (earth.z() <= in.ground_z + 1e-9) {
    earth.z() = in.ground_z;
    s.sub = SubPhase::Support;
    s.target = earth;  // fh is kept: the interrupted step is finished at the resume
  } else {
    s.sub = SubPhase::Placement;
    s.target = Vec3(earth.x(), earth.y(), in.ground_z);
  }
  s.foot_earth = earth;
  s.foot_body = transform_point(in.invh, earth);
  return s;
}

}  // namespace asv
