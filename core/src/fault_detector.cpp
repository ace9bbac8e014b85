#include "asv/fault_detector.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace asv {

namespace {
bool finite(const Vec3& v) { return v.allFinite(); }
}  // namespace

std::optional<FootState> check_leg_state(int channel_leg, const LegStateSample& s, int64_t tick, int64_t last_tick,
                                         std::string* why) {
  auto fail = [&](const std::string& w) -> std::optional<FootState> {
    if (why) *why = w;
    return std::nullopt;
  };
  if (s.leg < 1 || s.leg > kNumLegs) return fail("leg " + std::to_string(s.leg) + " is not 1..6");
  if (s.sub_phase < 0 || s.sub_phase > 3) return fail("sub_phase " + std::to_string(s.sub_phase) + " is not 0..3");
  if (!finite(s.foot_earth) || !finite(s.foot_body) || !finite(s.target) || !finite(s.foothold) ||
      !finite(s.old_foothold) || !std::isfinite(s.joints.d1) || !std::isfinite(s.joints.d2) ||
      !std::isfinite(s.joints.theta))
    return fail("non-finite position or joint value");
  if (s.leg != channel_leg)
    return fail("leg " + std::to_string(s.leg) + " on LEG_STATE_" + std::to_string(channel_leg));
  // Joints beyond the mechanical limits that the leg itself reports (its WARN_JOINT_LIMIT) are the
  // truth about a foot the gait has taken out of its volume: a warning in BODY_STATE, not a leg
  // fault. Beyond the limits without that warning, the state contradicts itself: invalid.
  if (!s.reports_joint_limit && !joint_limits(s.leg).within(s.joints, 1e-3))
    return fail("joints beyond the mechanical limits (d1 " + std::to_string(s.joints.d1) + ", d2 " +
                std::to_string(s.joints.d2) + ", theta " + std::to_string(s.joints.theta) +
                ") that the leg does not report");
  if (s.tick > tick)
    return fail("tick " + std::to_string(s.tick) + " is ahead of the supervisor's " + std::to_string(tick));
  if (s.tick < last_tick)
    return fail("tick " + std::to_string(s.tick) + " is older than its last state's " + std::to_string(last_tick));
  FootState st;
  st.sub = static_cast<SubPhase>(s.sub_phase);
  st.foot_earth = s.foot_earth;
  st.foot_body = s.foot_body;
  st.target = s.target;
  st.foothold = s.foothold;
  st.old_foothold = s.old_foothold;
  return st;
}

FaultDetector::FaultDetector(const FaultDetectorConfig& config) : config_(config) {
  if (!(config_.dt > 0.0) || !std::isfinite(config_.dt))
    throw std::invalid_argument("FaultDetectorConfig.dt must be finite and > 0");
  if (config_.miss_limit < 1) throw std::invalid_argument("FaultDetectorConfig.miss_limit must be >= 1");
  if (!(config_.miss_grace_ticks >= 0.0 && config_.miss_grace_ticks < 1.0))
    throw std::invalid_argument("FaultDetectorConfig.miss_grace_ticks must be in [0, 1) (0: no grace)");
  if (!(config_.common_mode_excuse_s >= 0.0))
    throw std::invalid_argument("FaultDetectorConfig.common_mode_excuse_s must be >= 0 (0: off)");
  if (config_.common_mode_min_legs < 1 || config_.common_mode_one_in < 1)
    throw std::invalid_argument("FaultDetectorConfig.common_mode_min_legs and common_mode_one_in must be >= 1");
  if (!(config_.short_tick_fraction >= 0.0 && config_.short_tick_fraction <= 1.0))
    throw std::invalid_argument("FaultDetectorConfig.short_tick_fraction must be in [0, 1] (0: off)");
  period_us_ = std::max<int64_t>(1, std::llround(config_.dt * 1e6));
  recovery_ticks_ = static_cast<int>(
      std::max<int64_t>(config_.recovery_min_ticks, std::llround(std::ceil(config_.recovery_s / config_.dt - 1e-9))));
}

int FaultDetector::silent_faulty_mask() const {
  int mask = 0;
  if (tick_ <= 0) return mask;
  for (int i = 0; i < kNumLegs; ++i)
    if (legs_[i].faulty && !legs_[i].in && !legs_[i].heard) mask |= 1 << i;
  return mask;
}

void FaultDetector::begin_tick(int64_t tick, int64_t now_us) {
  tick_ = tick;
  command_us_ = now_us;
  for (LegHealth& l : legs_) l.in = false, l.heard = false, l.invalid.clear();
}

void FaultDetector::invalid_state(int leg, int64_t tick, const std::string& why) {
  if (leg < 1 || leg > kNumLegs) return;
  LegHealth& l = legs_[leg - 1];
  if (tick == tick_ && l.invalid.empty()) l.invalid = why;
}

void FaultDetector::end_invalid(int i) {
  // the tick ends with only invalid states from this leg: faulty at once (a garbled leg)
  LegHealth& l = legs_[i];
  if (l.in || l.invalid.empty()) return;
  if (!l.faulty && started())
    declare_fault(i, "invalid state: " + l.invalid);
  else if (l.faulty)
    l.good = 0;
  l.invalid.clear();
}

LegStateVerdict FaultDetector::on_leg_state(int leg, const LegStateSample& s, int64_t last_tick) {
  if (leg < 1 || leg > kNumLegs) throw std::invalid_argument("leg must be 1..6");
  const int i = leg - 1;
  LegHealth& l = legs_[i];
  LegStateVerdict v;
  std::string why;
  auto st = check_leg_state(leg, s, tick_, last_tick, &why);
  if (!st) {
    v.rejected = true;
    if (s.tick == tick_ && l.invalid.empty()) l.invalid = why;  // judged at the end of the tick
    return v;
  }
  v.state = *st;
  l.heard = true;
  if (l.grace && s.tick >= l.grace_tick) {
    l.grace = false;  // the missed state came within the grace: late, alive
    l.missed = config_.miss_limit - 1;
    ++stats_.graced;
  }
  // the leg's own verdict (for example an actuator fault): faulty at once; its state is still
  // where its foot is
  if (s.reports_faulty && !l.faulty && started()) declare_fault(i, "the leg reports itself faulty (mode FAULTY)");
  if (s.tick != tick_) {
    // late: newer than what the supervisor has, so it replaces the last good one; else stale
    v.update = s.tick > last_tick;
    if (l.faulty) l.good = 0, l.wait = true;
    return v;
  }
  if (l.in) return v;  // duplicate
  v.update = true;
  v.on_time = true;
  l.in = true;
  l.warn_joint_limit = s.reports_joint_limit;
  l.warn_ik_domain = s.reports_ik_domain;
  l.missed = 0;
  if (l.faulty) {
    l.wait = true;
    // ready: in support, not reporting itself faulty, and on time for recovery_s in a row
    l.good = st->sub == SubPhase::Support && !s.reports_faulty ? l.good + 1 : 0;
    if (l.good >= recovery_ticks_) recover(i);
  }
  return v;
}

bool FaultDetector::awaited(int leg) const {
  const LegHealth& l = legs_[leg - 1];
  return !l.faulty || l.wait;
}

bool FaultDetector::replies_complete() const {
  for (int leg = 1; leg <= kNumLegs; ++leg)
    if (!legs_[leg - 1].in && awaited(leg)) return false;
  return true;
}

void FaultDetector::boundary() {
  for (int i = 0; i < kNumLegs; ++i) end_invalid(i);
  for (int i = 0; i < kNumLegs; ++i)
    if (!legs_[i].in) miss(i, "", false, false, 0);
}

void FaultDetector::realtime_boundary(int64_t now_us) {
  for (int i = 0; i < kNumLegs; ++i) end_invalid(i);
  int late = 0, healthy = 0;
  for (const LegHealth& l : legs_) {
    healthy += !l.faulty;
    late += !l.in && !l.faulty;
  }
  // Common mode: when several of the healthy legs are late together, the platform stalled (a VM
  // losing its CPUs, the supervisor descheduled), not one leg: those misses count as late states
  // but not towards a leg fault, for a limited time; dead processes are also caught by their
  // heartbeat (docs/fault_tolerance.md).
  const bool common = late >= config_.common_mode_min_legs && config_.common_mode_one_in * late >= healthy;
  common_streak_ = common ? common_streak_ + 1 : 0;
  bool excuse = common && common_streak_ * config_.dt <= config_.common_mode_excuse_s + 1e-9;
  if (excuse) ++stats_.common_mode_ticks;
  // A tick whose LEG_COMMAND went out late left the legs less than the fraction of a tick to
  // answer: its late states are counted, but are not misses.
  if (late && now_us - command_us_ < static_cast<int64_t>(period_us_ * config_.short_tick_fraction)) {
    excuse = true;
    ++stats_.short_ticks;
  }
  for (int i = 0; i < kNumLegs; ++i)
    if (!legs_[i].in && (legs_[i].faulty || !excuse)) miss(i, "", false, true, now_us);
  if (late) {
    stats_.late_leg_states += late;
    ++stats_.late_ticks;
  }
}

void FaultDetector::reply_timeout(const std::string& why) {
  for (int i = 0; i < kNumLegs; ++i) end_invalid(i);
  for (int i = 0; i < kNumLegs; ++i)
    if (!legs_[i].in && awaited(i + 1)) miss(i, why, true, false, 0);
}

void FaultDetector::miss(int i, const std::string& why_if_fault, bool at_once, bool may_wait, int64_t now_us) {
  LegHealth& l = legs_[i];
  if (l.faulty) {
    // a silent faulty leg (its foot is locked to the body in the next step)
    l.good = 0;
    l.wait = false;
    return;
  }
  if (at_once) {
    declare_fault(i, why_if_fault);
    return;
  }
  if (++l.missed < config_.miss_limit || l.grace) return;
  const int64_t grace_us = static_cast<int64_t>(period_us_ * config_.miss_grace_ticks);
  if (config_.realtime && may_wait && grace_us > 0) {
    // the N-th miss: the state of this tick still has the grace to come (a process that was
    // descheduled for two ticks is late, not dead); a dead leg is declared then (poll())
    l.grace = true;
    l.grace_until_us = now_us + grace_us;
    l.grace_tick = tick_;
    return;
  }
  declare_fault(i, std::to_string(l.missed) + " consecutive states missed");
}

void FaultDetector::declare_fault(int i, const std::string& why) {
  LegHealth& l = legs_[i];
  if (l.faulty) return;
  l.faulty = true;
  l.missed = 0, l.good = 0, l.wait = false;
  l.grace = false;
  l.fault_tick = tick_;
  FaultNotice n;
  n.kind = FaultNotice::Kind::LegFault;
  n.leg = i + 1;
  n.cause = why;
  if (l.inject_tick >= 0) n.since_tick = l.inject_tick, n.since_utime = l.inject_utime;
  const bool first = fault_start_tick_ < 0;
  if (config_.containment && first) {
    n.begins_containment = true;
    containing_ = true;
    fault_start_tick_ = tick_;
    safe_stop_ = false;
  }
  resume_pending_ = false;
  note(std::move(n));
}

void FaultDetector::recover(int i) {
  LegHealth& l = legs_[i];
  l.faulty = false;
  l.good = 0, l.missed = 0;
  FaultNotice n;
  n.kind = FaultNotice::Kind::LegRecovered;
  n.leg = i + 1;
  n.fault_tick = l.fault_tick;
  if (l.restart_tick >= 0) n.since_tick = l.restart_tick, n.since_utime = l.restart_utime;
  note(std::move(n));
  l.inject_tick = l.inject_utime = l.restart_tick = l.restart_utime = -1;
  if (faulty_mask() != 0 || !containing_) {
    if (faulty_mask() == 0) fault_start_tick_ = -1;
    return;
  }
  resume_pending_ = true;
  if (config_.auto_resume && safe_stop_) {
    resume("--auto-resume");
  } else {
    FaultNotice r;
    r.kind = FaultNotice::Kind::EveryLegReady;
    r.standing = safe_stop_;
    note(std::move(r));
  }
}

void FaultDetector::resume(const std::string& why) {
  resume_pending_ = false;
  FaultNotice n;
  n.kind = FaultNotice::Kind::WalkingResumed;
  n.cause = why;
  n.since_tick = fault_start_tick_;
  fault_start_tick_ = -1;
  containing_ = false;
  note(std::move(n));
}

void FaultDetector::tick_processed(const BodyRates& rates, int supporting_mask) {
  if (!containing_ || safe_stop_ || fault_start_tick_ < 0) return;
  if (rates.trans.norm() > config_.standstill_rate || rates.rot.norm() > config_.standstill_rate) return;
  for (int i = 0; i < kNumLegs; ++i)
    if (!legs_[i].faulty && !(supporting_mask & (1 << i))) return;
  safe_stop_ = true;
  FaultNotice n;
  n.kind = FaultNotice::Kind::SafeStop;
  n.since_tick = fault_start_tick_;
  note(std::move(n));
  if (resume_pending_ && config_.auto_resume && faulty_mask() == 0) resume("--auto-resume");
}

bool FaultDetector::refuses_motion() const {
  return config_.containment && (faulty_mask() != 0 || (containing_ && !safe_stop_));
}

void FaultDetector::motion_command(const std::string& who) {
  if (resume_pending_) resume(who);
}

void FaultDetector::poll(int64_t now_us) {
  for (int i = 0; i < kNumLegs; ++i)
    if (legs_[i].grace && now_us >= legs_[i].grace_until_us) {
      legs_[i].grace = false;
      declare_fault(i, std::to_string(config_.miss_limit) + " consecutive states missed");
    }
  // a leg heard once whose heartbeat stopped
  for (int i = 0; i < kNumLegs; ++i) {
    const LegHealth& l = legs_[i];
    if (!l.faulty && l.heartbeat_us >= 0 && now_us - l.heartbeat_us > config_.heartbeat_timeout_us)
      declare_fault(i, "no HEARTBEAT for " + std::to_string((now_us - l.heartbeat_us) / 1000) + " ms");
  }
}

std::optional<int64_t> FaultDetector::next_deadline() const {
  std::optional<int64_t> w;
  for (const LegHealth& l : legs_)
    if (l.grace && (!w || l.grace_until_us < *w)) w = l.grace_until_us;
  return w;
}

void FaultDetector::heartbeat(int leg, int64_t pid, int64_t now_us) {
  if (leg < 1 || leg > kNumLegs) return;
  legs_[leg - 1].heartbeat_us = now_us;
  legs_[leg - 1].pid = pid;
}

void FaultDetector::injection(int leg, int64_t utime) {
  if (leg < 1 || leg > kNumLegs) return;
  LegHealth& l = legs_[leg - 1];
  if (!l.faulty && l.inject_tick < 0) l.inject_tick = tick_, l.inject_utime = utime;
}

void FaultDetector::restart(int leg, int64_t utime) {
  if (leg < 1 || leg > kNumLegs) return;
  legs_[leg - 1].restart_tick = tick_, legs_[leg - 1].restart_utime = utime;
}

void FaultDetector::note(FaultNotice n) {
  n.tick = tick_;
  notices_.push_back(std::move(n));
}

std::vector<FaultNotice> FaultDetector::take_notices() {
  std::vector<FaultNotice> out;
  out.swap(notices_);
  return out;
}

int FaultDetector::faulty_mask() const {
  int mask = 0;
  for (int i = 0; i < kNumLegs; ++i)
    if (legs_[i].faulty) mask |= 1 << i;
  return mask;
}

int FaultDetector::late_mask() const {
  int mask = 0;
  for (int i = 0; i < kNumLegs; ++i)
    if (!legs_[i].in && !legs_[i].faulty) mask |= 1 << i;
  return mask;
}

}  // namespace asv
