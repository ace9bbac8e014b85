#include "asv/input_checks.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "asv/lcm_glue.hpp"

namespace asv {

namespace {
using R = input_rejections_t;

InputVerdict refuse(int reason, const std::string& why) { return InputVerdict::refuse(reason, why); }

// Non-finite first (NaN, +-inf), then huge: REASON_NON_FINITE or REASON_OUT_OF_RANGE.
InputVerdict bounded(const double* v, int n, double limit, const char* field) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return refuse(R::REASON_NON_FINITE, std::string(field) + " is not finite");
    if (std::abs(v[i]) > limit)
      return refuse(R::REASON_OUT_OF_RANGE, std::string(field) + " beyond +-" + std::to_string(limit));
  }
  return {};
}

#define ASV_CHECK(expr)       \
  do {                        \
    InputVerdict v_ = (expr); \
    if (!v_.ok()) return v_;  \
  } while (0)
}  // namespace

InputVerdict check_times(int64_t utime, int64_t tick, double t, const InputContext& c) {
  if (utime < 0) return refuse(R::REASON_BAD_TIME, "utime " + std::to_string(utime) + " is negative");
  if (c.now_us >= 0 && utime > c.now_us + kMaxFutureUs)
    return refuse(R::REASON_BAD_TIME, "utime " + std::to_string(utime) + " is more than a day ahead");
  if (!std::isfinite(t)) return refuse(R::REASON_NON_FINITE, "t is not finite");
  if (c.dt > 0.0) {
    // t = k dt exactly as the supervisor computes it (walk_cycle: tick * dt)
    const double want = static_cast<double>(tick) * c.dt;
    if (std::abs(t - want) > 1e-6 * std::max(1.0, std::abs(want)))
      return refuse(R::REASON_BAD_TIME, "t " + std::to_string(t) + " is not tick " + std::to_string(tick) + " x dt");
  }
  return {};
}

namespace {
// A message that carries its own dt (BODY_STATE, LEG_COMMAND): dt must be a tick length and the run's,
// and t must be tick x dt with that dt.
InputVerdict check_tick_length(double dt, int64_t utime, int64_t tick, double t, const InputContext& c) {
  if (!std::isfinite(dt) || !(dt > 0.0) || dt > 10.0)
    return refuse(std::isfinite(dt) ? R::REASON_BAD_TIME : R::REASON_NON_FINITE, "dt is not a tick length");
  if (c.dt > 0.0 && dt != c.dt) return refuse(R::REASON_BAD_TIME, "dt " + std::to_string(dt) + " is not the run's");
  InputContext cc = c;
  cc.dt = dt;
  return check_times(utime, tick, t, cc);
}

// utime of a message without a tick (EVENT, HEARTBEAT, TICK_ACK): not negative, not a day ahead
InputVerdict check_utime(int64_t utime, const InputContext& c) {
  if (utime < 0 || (c.now_us >= 0 && utime > c.now_us + kMaxFutureUs))
    return refuse(R::REASON_BAD_TIME, "utime negative or a day ahead");
  return {};
}
}  // namespace

InputVerdict check_body_state(const body_state_t& m, const InputContext& c) {
  if (m.tick < 0) return refuse(R::REASON_OUT_OF_RANGE, "tick " + std::to_string(m.tick) + " is negative");
  ASV_CHECK(check_tick_length(m.dt, m.utime, m.tick, m.t, c));
  if (m.run_ticks < 0) return refuse(R::REASON_OUT_OF_RANGE, "run_ticks is negative");
  // driver_command_t's GAIT_WAVE 1 and GAIT_FTL 2, body_state_t::GAIT_CREEP 3 (docs/creep.md)
  if (m.gait != 1 && m.gait != 2 && m.gait != body_state_t::GAIT_CREEP)
    return refuse(R::REASON_OUT_OF_RANGE, "gait is not 1, 2 or 3");
  if (m.mode < 0 || m.mode > 3) return refuse(R::REASON_OUT_OF_RANGE, "mode is not 0..3");
  if (m.wave_direction < 0 || m.wave_direction > 1) return refuse(R::REASON_OUT_OF_RANGE, "wave_direction not 0, 1");
  if (m.input_source < 0 || m.input_source > 2) return refuse(R::REASON_OUT_OF_RANGE, "input_source is not 0..2");
  ASV_CHECK(bounded(m.position, 3, kMaxCoordinate, "position"));
  ASV_CHECK(bounded(m.euler, 3, kMaxCoordinate, "euler"));
  ASV_CHECK(bounded(m.ordered_rates, 6, kMaxRate, "ordered_rates"));
  ASV_CHECK(bounded(m.rates, 6, kMaxRate, "rates"));
  ASV_CHECK(bounded(m.earth_velocity, 3, kMaxRate, "earth_velocity"));
  const double in[5] = {m.input_vx, m.input_vy, m.input_wz, m.input_speed, m.input_heading};
  ASV_CHECK(bounded(in, 5, kMaxRate, "input"));
  if (std::isnan(m.period)) return refuse(R::REASON_NON_FINITE, "period is NaN");
  if (!(m.body_phase >= 0.0 && m.body_phase <= 1.0)) return refuse(R::REASON_OUT_OF_RANGE, "body_phase not 0..1");
  if (std::isnan(m.stability_margin) || m.stability_margin > kMaxCoordinate)  // -inf: no supporting foot
    return refuse(R::REASON_NON_FINITE, "stability_margin is NaN or huge");
  if (m.late_leg_states < 0 || m.clamped_commands < 0 || m.rejected_commands < 0 || m.input_seq < 0)
    return refuse(R::REASON_OUT_OF_RANGE, "a counter is negative");
  return {};
}

InputVerdict check_leg_state_message(const leg_state_t& m, int channel_leg, const InputContext& c) {
  if (m.leg < 1 || m.leg > 6) return refuse(R::REASON_OUT_OF_RANGE, "leg " + std::to_string(m.leg) + " is not 1..6");
  if (m.leg != channel_leg)
    return refuse(R::REASON_WRONG_LEG, "leg " + std::to_string(m.leg) + " on LEG_STATE_" + std::to_string(channel_leg));
  if (m.tick < 1) return refuse(R::REASON_OUT_OF_RANGE, "tick " + std::to_string(m.tick) + " is not >= 1");
  ASV_CHECK(check_times(m.utime, m.tick, m.t, c));
  if (m.sub_phase < 0 || m.sub_phase > 3) return refuse(R::REASON_OUT_OF_RANGE, "sub_phase is not 0..3");
  if (m.mode < 0 || m.mode > 3) return refuse(R::REASON_OUT_OF_RANGE, "mode is not 0..3");
  // NaN is what a garbled leg sends (its own fault, judged by the supervisor); inf and huge values
  // are not: a leg's positions are where its foot can be
  const double* earth[4] = {m.foot_earth, m.foot_target, m.foothold, m.old_foothold};
  for (const double* p : earth)
    for (int i = 0; i < 3; ++i)
      if (std::isinf(p[i]) || std::abs(p[i]) > kMaxCoordinate)
        return refuse(R::REASON_OUT_OF_RANGE, "an earth-frame position is infinite or beyond 1e6 m");
  const double body[7] = {m.foot_body[0], m.foot_body[1], m.foot_body[2], m.d1, m.d2, m.theta, 0.0};
  for (double v : body)
    if (std::isinf(v) || std::abs(v) > kMaxBodyCoordinate)
      return refuse(R::REASON_OUT_OF_RANGE, "foot_body or a joint is infinite or beyond 10 m");
  return {};
}

InputVerdict check_leg_command_message(const leg_command_t& m, const InputContext& c) {
  if (m.tick < 1) return refuse(R::REASON_OUT_OF_RANGE, "tick " + std::to_string(m.tick) + " is not >= 1");
  ASV_CHECK(check_tick_length(m.dt, m.utime, m.tick, m.t, c));
  const double* h = &m.h[0][0];
  const double* invh = &m.invh[0][0];
  ASV_CHECK(bounded(h, 16, kMaxCoordinate, "h"));
  ASV_CHECK(bounded(invh, 16, kMaxCoordinate, "invh"));
  ASV_CHECK(bounded(m.trans_rate, 3, kMaxRate, "trans_rate"));
  ASV_CHECK(bounded(m.rot_rate, 3, kMaxRate, "rot_rate"));
  for (int i = 0; i < 6; ++i) {
    if (m.echo_valid[i]) {
      const double* e[4] = {m.echo_foot_earth[i], m.echo_foot_target[i], m.echo_foothold[i], m.echo_old_foothold[i]};
      for (const double* p : e) ASV_CHECK(bounded(p, 3, kMaxCoordinate, "an echoed position"));
    }
    if (i >= 2) ASV_CHECK(bounded(m.follow_target[i], 3, kMaxCoordinate, "follow_target"));
  }
  return {};
}

InputVerdict check_event_message(const event_t& m, const InputContext& c) {
  if (!text_terminated(m.process) || !text_terminated(m.text))
    return refuse(R::REASON_BAD_TEXT, "process or text without its terminating NUL");
  if (m.severity < 0 || m.severity > 2) return refuse(R::REASON_OUT_OF_RANGE, "severity is not 0..2");
  if (m.kind < 1 || m.kind > 63) return refuse(R::REASON_OUT_OF_RANGE, "kind " + std::to_string(m.kind) + " unknown");
  if (m.leg < 0 || m.leg > 6) return refuse(R::REASON_OUT_OF_RANGE, "leg " + std::to_string(m.leg) + " is not 0..6");
  if (m.tick < -1) return refuse(R::REASON_OUT_OF_RANGE, "tick is below -1");
  ASV_CHECK(check_utime(m.utime, c));
  const std::string who = get_text(m.process);
  if (!is_set_process(who) && who != "launcher" && who != "sim")
    return refuse(R::REASON_FOREIGN, "process '" + who + "' is not the set's");
  // each kind from who reports it (docs/security.md): the supervisor's decisions, the launcher's (or
  // asv_sim's) process deaths and restarts, a leg's own hold
  using E = event_t;
  switch (m.kind) {
    case E::KIND_LEG_FAULT:
    case E::KIND_LEG_RECOVERED:
    case E::KIND_SAFE_STOP:
    case E::KIND_WALKING_RESUMED:
    case E::KIND_RUN_STARTED:
    case E::KIND_RUN_FINISHED:
    case E::KIND_TIMEOUT:
      if (who != "supervisor") return refuse(R::REASON_IMPERSONATION, "'" + who + "' reports the supervisor's kind");
      break;
    case E::KIND_PROCESS_DIED:
    case E::KIND_PROCESS_RESTARTED:
      if (who != "launcher" && who != "sim")
        return refuse(R::REASON_IMPERSONATION, "'" + who + "' reports a process death or restart");
      break;
    case E::KIND_LEG_HOLDING:
      if (who != "leg" + std::to_string(m.leg)) return refuse(R::REASON_IMPERSONATION, "a hold not by its leg");
      break;
    default:
      break;
  }
  return {};
}

InputVerdict check_heartbeat_message(const heartbeat_t& m, const InputContext& c) {
  if (!text_terminated(m.name)) return refuse(R::REASON_BAD_TEXT, "name without its terminating NUL");
  const std::string name = get_text(m.name);
  if (!is_set_process(name)) return refuse(R::REASON_FOREIGN, "process '" + name + "' is not the set's");
  if (m.pid <= 0) return refuse(R::REASON_OUT_OF_RANGE, "pid " + std::to_string(m.pid) + " is not > 0");
  if (m.state < 0 || m.state > 4) return refuse(R::REASON_OUT_OF_RANGE, "state is not 0..4");
  if (m.seq < 1 || m.tick < 0 || m.received < 0 || m.malformed < 0 || m.rejected < 0)
    return refuse(R::REASON_OUT_OF_RANGE, "a counter is negative");
  ASV_CHECK(check_utime(m.utime, c));
  return {};
}

InputVerdict check_tick_ack_message(const tick_ack_t& m, const InputContext& c) {
  if (!text_terminated(m.node)) return refuse(R::REASON_BAD_TEXT, "node without its terminating NUL");
  const std::string node = get_text(m.node);
  if (!is_set_process(node)) return refuse(R::REASON_FOREIGN, "node '" + node + "' is not the set's");
  ASV_CHECK(check_utime(m.utime, c));
  return {};
}

bool is_set_process(const std::string& n) {
  if (n == "supervisor" || n == "terrain" || n == "recorder" || n == "vehicle" || n == "display" || n == "arbiter")
    return true;
  auto numbered = [&](const char* stem, std::size_t len) {
    return n.size() == len + 1 && n.compare(0, len, stem) == 0 && n[len] >= '1' && n[len] <= '6';
  };
  return numbered("leg", 3) || numbered("arbiter", 7);
}

int PidBinding::heard(const std::string& name, int64_t pid, int64_t seq, int64_t now_us) {
  auto it = bound_.find(name);
  if (it != bound_.end() && it->second.pid == pid) {
    if (seq <= it->second.seq) return R::REASON_TICK_OLD;
    it->second.seq = seq, it->second.last_us = now_us;
    return -1;
  }
  if (it == bound_.end() || now_us - it->second.last_us > rebind_after_us_) {
    bound_[name] = Bound{pid, now_us, seq};
    return -1;
  }
  return R::REASON_IMPERSONATION;
}

bool leg_state_finite(const leg_state_t& l) {
  const double v[15] = {l.foot_earth[0],
                        l.foot_earth[1],
                        l.foot_earth[2],
                        l.foot_body[0],
                        l.foot_body[1],
                        l.foot_body[2],
                        l.foothold[0],
                        l.foothold[1],
                        l.foothold[2],
                        l.old_foothold[0],
                        l.old_foothold[1],
                        l.old_foothold[2],
                        l.d1,
                        l.d2,
                        l.theta};
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

bool TickStreamGuard::body(const body_state_t& b, int64_t now_us) {
  if (!admit(c_, check_body_state(b, InputContext{dt_, now_us}))) return false;
  if (dt_ <= 0.0) dt_ = b.dt;
  return true;
}

int TickStreamGuard::leg(const leg_state_t& l, const std::string& channel, int64_t now_us, bool* valid) {
  const std::string stem = "LEG_STATE_";
  int n = 0;
  if (channel.size() == stem.size() + 1 && channel.compare(0, stem.size(), stem) == 0) n = channel.back() - '0';
  if (n < 1 || n > 6) return c_.reject(R::REASON_WRONG_LEG), -1;
  if (!admit(c_, check_leg_state_message(l, n, InputContext{dt_, now_us}))) return -1;
  if (valid) *valid = leg_state_finite(l);
  return n - 1;
}

bool TickStreamGuard::command(const leg_command_t& m, int64_t now_us) {
  return admit(c_, check_leg_command_message(m, InputContext{dt_, now_us}));
}

bool TickStreamGuard::event_from(const event_t& e, const std::string& from, int64_t now_us) {
  if (!admit(c_, check_event_message(e, InputContext{0.0, now_us}))) return false;
  return get_text(e.process) == from;
}

bool EventBudget::allow(int64_t now_us) {
  if (tokens_ < 0.0) tokens_ = burst_, last_us_ = now_us;
  if (now_us > last_us_) {
    tokens_ = std::min<double>(burst_, tokens_ + static_cast<double>(now_us - last_us_) / period_us_);
    last_us_ = now_us;
  }
  if (tokens_ >= 1.0) {
    tokens_ -= 1.0;
    return true;
  }
  ++suppressed_;
  return false;
}

}  // namespace asv
