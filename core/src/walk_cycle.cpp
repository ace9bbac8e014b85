// walk.c main loop (calculation phase), in the order docs/conventions.md "One tick" fixes.
#include "asv/walk_cycle.hpp"

#include <cmath>
#include <stdexcept>

#include "asv/leg_phase.hpp"
#include "asv/optimal_period.hpp"
#include "asv/stability.hpp"
#include "asv/steering.hpp"
#include "asv/walk_laws.hpp"

namespace asv {

WalkSupervisor::WalkSupervisor(const WalkConfig& config, Gait gait, std::shared_ptr<const SupportPlaneModel> ground)
    : config_(config),
      ground_(config.terrain ? std::make_shared<FittedSupportPlane>() : std::move(ground)),  // docs/terrain.md
      cwv_(working_volumes(config.working_volume)) {
  if (!(config.dt > 0.0) || !std::isfinite(config.dt))
    throw std::invalid_argument("WalkConfig.dt must be finite and > 0");
  if (!(config.min_period > 0.0)) throw std::invalid_argument("WalkConfig.min_period must be > 0");
  check_creep_gait(config.creep);
  reset(gait);
}

void WalkSupervisor::reset(Gait gait) {
  // init.c (and, unlike the listing, leg_phase.c's static body phase and ft_traj.c's flags too)
  gait_ = gait;
  pose_ = Pose{};
  rates_ = BodyRates{};
  body_phase_ = 0.0;
  direction_ = WaveDirection::Forward;
  period_ = thesis::kLongTime;
  yaw_offset_ = 0.0;
  rel_phase_ = gait_relative_phases(gait, config_.beta, config_.creep);  // creep: docs/creep.md
  phase_ = leg_phases(body_phase_, rel_phase_);
  for (int leg = 1; leg <= kNumLegs; ++leg) legs_[leg - 1] = LegReport{initial_foot_state(leg), tick_, true};
  // init.c puts the six feet down at the tripod swap. A leg whose phase is already past its support there (only
  // in the creep gait with a placing offset > 0: lift-off or placement, docs/creep.md) starts in that sub-phase,
  // with the target its first tick would set (ft_traj.c: lift height above the foot; a placement of a foot that is
  // down already: where it stands), so that the period law of the first tick does not count it as supporting and
  // a leg rebuilt from this state lifts.
  for (int i = 0; i < kNumLegs; ++i) {
    if (!(phase_[i] > config_.beta)) continue;
    FootState& st = legs_[i].state;
    st.sub = sub_phase_of(phase_[i], period_, config_.beta).sub;
    if (st.sub == SubPhase::Liftoff) st.target.z() = st.foot_earth.z() + thesis::kFootLiftHeight;
  }
  if (config_.terrain) stand_on_ground();  // docs/terrain.md "The controller on terrain"
}

void WalkSupervisor::stand_on_ground() {
  const Mat4 invh = inverse_transform(homogeneous_transform(pose_));
  for (int i = 0; i < kNumLegs; ++i) {
    FootState& st = legs_[i].state;
    const double z = config_.stance_ground[i];
    st.foot_earth.z() = st.foothold.z() = st.old_foothold.z() = z;
    st.target.z() = st.sub == SubPhase::Liftoff ? z + thesis::kFootLiftHeight : z;
    st.foot_body = transform_point(invh, st.foot_earth);
  }
}

SupervisorTick WalkSupervisor::step(const DriverInput& input) {
  SupervisorTick out;
  if (input.kind == DriverInput::Kind::Reset) {
    reset(input.gait);
    out.reset = true;
  }
  ++tick_;
  out.tick = tick_;
  out.t = static_cast<double>(tick_) * config_.dt;
  out.gait = gait_;

  // on a terrain the volumes shifted for the slope of the body these feet are measured in (terrain_footing.hpp)
  const PerLeg<WorkingVolume> cwv = config_.terrain ? slope_volumes(cwv_, homogeneous_transform(pose_)) : cwv_;
  PerLeg<Vec3> foot_earth, foot_body, footholds;
  PerLeg<SubPhase> sub;
  PerLeg<bool> supporting;
  for (int i = 0; i < kNumLegs; ++i) {
    foot_earth[i] = legs_[i].state.foot_earth;
    foot_body[i] = legs_[i].state.foot_body;
    footholds[i] = legs_[i].state.foothold;
    sub[i] = legs_[i].state.sub;
    supporting[i] = sub[i] == SubPhase::Support;
  }

  // driver command (driver.c), with the FTL steering conversion (steering.c)
  OrderedRates ordered;
  if (containment_) {
    // containment: zero ordered rates (docs/fault_tolerance.md)
  } else if (input.kind == DriverInput::Kind::Motion && command_gait(input.gait) == command_gait(gait_)) {
    if (gait_ == Gait::Wave) {
      ordered = OrderedRates{input.vx, input.vy, input.wz};
    } else {
      // eq. 3.4's centroid: of the footholds (steering.c), or of the feet (docs/dynamics.md "The FTL turn")
      const PerLeg<Vec3>& c = config_.steering_centroid == SteeringCentroid::Feet ? foot_earth : footholds;
      ordered = steering_conversion(pose_, input.speed, input.heading, c, config_.dt).ordered;
    }
    if (gait_ == Gait::Ftl && config_.steering_law == SteeringLaw::Minmax) {  // minmax_steering.hpp
      PerLeg<Vec3> points;
      PerLeg<bool> counts;
      minmax_points(legs_, points, counts);
      const MinmaxSteeringResult m =
          minmax_steering(pose_, input.speed, input.heading, footholds, points, counts, cwv, config_.dt, yaw_offset_);
      yaw_offset_ = m.offset;
      ordered = m.steering.ordered;
      out.law.objective = m.objective, out.law.max_excursion = m.max_excursion, out.law.worst_leg = m.worst_leg;
      out.law.yaw_offset = wrap_angle(m.steering.desired_yaw - m.centroid_yaw);
    }
  }  // Stop, Reset, or rates of another gait: ordered zero, the filters bring the body to rest

  const SupportPlane plane = ground_->estimate(foot_earth, supporting);  // support.c
  const BodyMotionStep body =
      body_motion_step(pose_, rates_, ordered, plane, config_.body, config_.dt);  // body_rates.c
  out.warn_cwv = outside_cwv(foot_body, sub, cwv);                                // con_work_vol.c
  // legs whose actuators hold (no state last tick): the foot is fixed in the body frame
  for (int i = 0; i < kNumLegs; ++i) {
    if (!locked_[i]) continue;
    FootState& st = legs_[i].state;
    // a foot dragged off the foothold it stands on takes the foothold along (its follower steps
    // where it really stands); one that a containment put down short of its fh keeps that fh
    const bool on_fh = stands_on_foothold(st);
    st.foot_earth = transform_point(body.h, st.foot_body);
    if (st.sub == SubPhase::Support && on_fh) st.foothold = st.foot_earth;
  }
  out.rebuild = locked_;
  locked_.fill(false);
  out.containment = containment_;
  if (containment_) {
    // phases and period frozen; the rate filters alone stop the body
    rates_ = body.rates;
  } else {
    OptimalPeriod op = optimal_period(phase_, foot_body, sub, body.rates, cwv, direction_, config_.beta);
    if (config_.period_law == PeriodLaw::Stability) {  // stability_period.hpp (the listing's direction rule kept)
      const StabilityPeriodResult sp =
          stability_period(period_law_legs(legs_, phase_, gait_, body.rates, body.invh, cwv), body.rates, cwv,
                           op.direction, std::abs(period_), config_.min_period, config_.dt, {}, config_.beta);
      op.period = sp.period;
      out.law.predicted_margin = sp.predicted_margin, out.law.target_period = sp.target_period;
    }
    if (config_.period_law == PeriodLaw::Held) op.period = config_.min_period;      // docs/creep.md "O(eps)"
    const Deceleration dec = decelerate(body.rates, op.period, config_.min_period,  // decelerate.c
                                        decel_factors(config_.decel_factors), config_.dt);
    double period = signed_period(dec.period, op.direction);
    if (gait_ == Gait::Creep) period = keep_sub_phase_ends(period, phase_, period_, config_.dt, config_.beta);
    body_phase_ = advance_body_phase(body_phase_, config_.dt, period);  // leg_phase.c
    phase_ = leg_phases(body_phase_, rel_phase_);
    rates_ = config_.zmp.active() ? zmp_limit_tick(body, plane, dec, out.zmp) : dec.rates;  // zmp_limit.hpp
    direction_ = op.direction;
    period_ = period;
    out.warn_decel = dec.slowed;
  }
  pose_ = body.pose;

  out.pose = pose_;
  out.h = body.h;
  out.invh = body.invh;
  out.ordered = body.ordered;
  out.rates = rates_;
  out.earth_velocity = body.earth_velocity;
  out.period = period_;
  out.direction = direction_;
  out.body_phase = body_phase_;
  out.phase = phase_;
  // FTL chain: leg i steps into the foothold leg i-2 abandoned (ft_traj.c: fh[i] = oldfh[i-2])
  for (int i = 0; i < kNumLegs; ++i) {
    out.follow_target[i] = i >= 2 ? legs_[i - 2].state.old_foothold : Vec3::Constant(std::nan(""));
  }
  return out;
}

void WalkSupervisor::update_leg(int leg, const FootState& state, int64_t tick) {
  if (leg < 1 || leg > kNumLegs) throw std::invalid_argument("leg must be 1..6");
  legs_[leg - 1] = LegReport{state, tick, true};
}

void WalkSupervisor::begin_containment() {
  if (containment_) return;
  containment_ = true;
  // For the planned resume (resume()): the tripod in the air now, how far it was, and the
  // supporting leg nearest the end of its support phase.
  const bool fwd = period_ >= 0.0;
  double best = 0.0;
  bool found = false;
  air_leg_ = 0;
  air_sub_ = SubPhase::Support;
  for (int i = 0; i < kNumLegs; ++i) {
    const SubPhase sub = sub_phase_of(phase_[i], period_, config_.beta).sub;
    if (sub != SubPhase::Support) {
      if (!air_leg_) air_leg_ = i + 1, air_sub_ = sub;
      continue;
    }
    const double progress = fwd ? phase_[i] : config_.beta - phase_[i];
    if (!found || progress > best) best = progress, resume_leg_ = i + 1, found = true;
  }
}

void WalkSupervisor::resume() {
  if (!containment_) return;
  containment_ = false;
  // Planned resume: a tripod that was in lift-off, or in transfer and put down short of its
  // footholds, lifts first and finishes that step (in FTL to the same footholds, so the chain is
  // kept: foot_trajectory()). A tripod that was already over its footholds (placement, or the last
  // transfer tick) has done its step: then, as with nobody in the air, the supporting leg nearest
  // the end of its support phase lifts first. Any other order makes an FTL leader lift in
  // mid-stroke, abandoning a foothold its follower cannot reach.
  if (air_leg_) {
    bool short_of_fh = air_sub_ == SubPhase::Liftoff;
    if (air_sub_ == SubPhase::Transfer) {
      const double rel = rel_phase_[air_leg_ - 1];
      for (int i = 0; i < kNumLegs; ++i) {
        const double d = std::abs(rel_phase_[i] - rel);
        if (d > 1e-9 && std::abs(d - 1.0) > 1e-9) continue;  // not of that tripod
        const FootState& st = legs_[i].state;
        if (!stands_on_foothold(st)) short_of_fh = true;
      }
    }
    if (short_of_fh) resume_leg_ = air_leg_;
  }

  const double target = period_ >= 0.0 ? config_.beta : 0.0;
  body_phase_ = modulus_one(target + rel_phase_[resume_leg_ - 1]);
  phase_ = leg_phases(body_phase_, rel_phase_);
}

void WalkSupervisor::set_locked(int leg) {
  if (leg < 1 || leg > kNumLegs) throw std::invalid_argument("leg must be 1..6");
  locked_[leg - 1] = true;
}

int WalkSupervisor::supporting_mask() const {
  int mask = 0;
  for (int i = 0; i < kNumLegs; ++i)
    if (legs_[i].state.sub == SubPhase::Support) mask |= 1 << i;
  return mask;
}

double WalkSupervisor::stability_margin(int exclude_mask) const {
  std::vector<Eigen::Vector2d> feet;
  for (int i = 0; i < kNumLegs; ++i) {
    const LegReport& l = legs_[i];
    if (l.state.sub == SubPhase::Support && !(exclude_mask & (1 << i)))
      feet.emplace_back(l.state.foot_earth.x(), l.state.foot_earth.y());
  }
  return asv::stability_margin(Eigen::Vector2d(pose_.position.x(), pose_.position.y()), feet);
}

LegTickCommand leg_tick_command(const SupervisorTick& t, const WalkSupervisor& sup, int leg) {
  LegTickCommand c;
  c.tick = t.tick;
  c.gait = command_gait(t.gait);  // a creeping leg follows the FTL foot rules
  c.working_volume = sup.config().working_volume;
  c.reset = t.reset;
  c.h = t.h;
  c.invh = t.invh;
  c.rates = t.rates;
  c.period = t.period;
  c.phase = t.phase[leg - 1];
  c.follow_target = t.follow_target[leg - 1];
  c.dt = sup.config().dt;
  c.hold = t.containment || t.rebuild[leg - 1];
  c.rebuild = t.rebuild[leg - 1];
  c.echo = sup.leg(leg).state;
  return c;
}

LegController::LegController(int leg) : leg_(leg) {
  if (leg < 1 || leg > kNumLegs) throw std::invalid_argument("leg must be 1..6");
}

LegTickResult LegController::step(const LegTickCommand& cmd) {
  LegTickResult r;
  if (cmd.reset) {
    // on a terrain init.c's stance stands on the ground: the supervisor's copy has its heights
    state_ = cmd.terrain && cmd.echo ? *cmd.echo : initial_foot_state(leg_);
  } else if (cmd.rebuild && cmd.echo) {
    state_ = *cmd.echo;  // the supervisor's copy: where the locked foot really is
    r.rebuilt = true;
  } else if (!state_) {
    // a fresh process: rebuild from the supervisor's copy (or init.c before any report)
    state_ = cmd.echo ? *cmd.echo : initial_foot_state(leg_);
    r.rebuilt = true;
  }
  WorkingVolume cwv = working_volume(leg_, cmd.working_volume);
  if (cmd.terrain) cwv = shifted_volume(cwv, slope_volume_shift(cmd.h));  // terrain_footing.hpp
  FootTickInput in;
  in.gait = cmd.gait;
  in.h = cmd.h;
  in.invh = cmd.invh;
  in.rates = cmd.rates;
  in.period = cmd.period;
  in.phase = cmd.phase;
  in.cwv = cwv;
  in.follow_target = cmd.follow_target;
  in.dt = cmd.dt;
  in.swing = cmd.swing;
  if (cmd.hold && cmd.terrain) {
    state_ = terrain_hold_trajectory(*state_, in, hold_placement_speed(cmd.period), *cmd.terrain);
  } else if (cmd.hold) {
    state_ = hold_trajectory(*state_, in, hold_placement_speed(cmd.period));  // containment
  } else if (cmd.terrain) {
    state_ = terrain_foot_trajectory(leg_, *state_, in, *cmd.terrain, &r.terrain);  // docs/terrain.md
  } else {
    state_ = foot_trajectory(leg_, *state_, in);  // ft_traj.c
  }
  const LegSolution sol = solve_leg(leg_, state_->foot_body, cwv);  // walk.c display section
  r.state = *state_;
  r.joints = sol.q;
  r.linkage = sol.link;
  r.outside_cwv = sol.outside_cwv;
  r.beyond_limits = sol.beyond_limits;
  r.ik_domain_error = sol.ik_domain_error;
  return r;
}

}  // namespace asv
