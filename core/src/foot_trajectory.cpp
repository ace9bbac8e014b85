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

void liftoff_step(FootState& s, bool first, double trans_time, double transfer_phase, double dt) {
  if (first) s.target = Vec3(s.foot_earth.x(), s.foot_earth.y(), s.foot_earth.z() + thesis::kFootLiftHeight);
  const double lift_time = trans_time * (thesis::kEndLiftPhase - transfer_phase);
  s.foot_earth.z() = approach(s.foot_earth.z(), s.target.z(), dt, lift_time);
}

FootState foot_trajectory(int leg, const FootState& prev, const FootTickInput& in) {
  using thesis::kBeginPlacePhase;
  using thesis::kFootLiftHeight;
  FootState s = prev;
  const double trans_time = (1.0 - in.beta) * std::abs(in.period);
  const SubPhaseOf sp = sub_phase_of(in.phase, in.period, in.beta);
  const bool first = sp.sub != prev.sub;
  const double tp = sp.transfer_phase;
  s.sub = sp.sub;

  switch (sp.sub) {
    case SubPhase::Support:
      // the foot is kept stationary on the ground (no slip)
      break;
    case SubPhase::Liftoff:
      liftoff_step(s, first, trans_time, tp, in.dt);
      break;
    case SubPhase::Transfer: {
      if (in.gait == Gait::Ftl) {
        if (first && !stands_on_foothold(s)) {
          // the step a containment interrupted (the foot was put down short of fh): it goes on
          // to the same fh, and oldfh stays the foothold the leg really left (fault tolerance)
          s.target = s.foothold;
        } else if (first) {
          // FTL targets are set once, at the first transfer tick
          s.old_foothold = s.foothold;
          if (is_front(leg)) {
            s.foothold = transform_point(in.h, ftl_front_foothold_body(leg, in.rates));
          } else {
            s.foothold = in.follow_target;  // oldfh[i-2]: where the leg ahead last stood
          }
          s.target = s.foothold;
        }
      } else {
        // wave gait: a new touchdown point every tick
        s.target = transform_point(in.h, wave_touchdown_body(in.cwv, in.rates));
      }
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
