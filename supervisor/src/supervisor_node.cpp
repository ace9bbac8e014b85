#include "asv/supervisor_node.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "asv/event_t.hpp"
#include "asv/leg_kinematics.hpp"
#include "asv/heartbeat_t.hpp"
#include "asv/leg_command_t.hpp"
#include "asv/messages.hpp"
#include "asv/process.hpp"

namespace asv {

namespace {
// standstill (safe stop): every body rate below 1 mm/s and 1 mrad/s
constexpr double kStandstillRate = 1e-3;
}  // namespace

SupervisorOptions supervisor_options(const Scenario& sc) {
  SupervisorOptions so;
  so.walk.dt = sc.dt;
  so.walk.working_volume = sc.working_volume;
  so.walk.min_period = sc.min_period;
  so.walk.decel_factors = sc.decel_factors;
  so.walk.period_law = sc.period_law;
  so.gait = sc.gait;
  so.commands = sc.commands;
  so.run_ticks = sc.ticks();
  so.auto_resume = sc.auto_resume;
  return so;
}

SupervisorNode::SupervisorNode(TransportRef transport, SupervisorOptions options, Clock clock)
    : lcm_(std::move(transport)),
      opt_(std::move(options)),
      clock_(std::move(clock)),
      subs_(lcm_, counters_),
      sup_(opt_.walk, opt_.gait) {
  active_.input.kind = DriverInput::Kind::Stop;
  active_.input.gait = opt_.gait;
  for (int leg = 1; leg <= kNumLegs; ++leg)
    subs_.on<leg_state_t>(leg_state_channel(leg),
                          [this, leg](const leg_state_t& m, const std::string&) { on_leg_state(leg, m); });
  subs_.on<event_t>("EVENT", [this](const event_t& m, const std::string&) { on_event(m); });
  inject_tick_.fill(-1), inject_utime_.fill(-1), restart_tick_.fill(-1), restart_utime_.fill(-1);
  fault_tick_.fill(-1), hb_last_us_.fill(-1), hb_pid_.fill(-1);
  subs_.on<tick_ack_t>("TICK_ACK", [this](const tick_ack_t& m, const std::string&) { on_ack(m); });
  subs_.on<driver_command_t>("DRIVER_COMMAND",
                             [this](const driver_command_t& m, const std::string&) { on_driver_command(m); });
  subs_.on<heartbeat_t>("HEARTBEAT", [this](const heartbeat_t& h, const std::string&) { on_heartbeat(h); });
  period_us_ = std::max<int64_t>(1, std::llround(opt_.walk.dt * 1e6));
}

void SupervisorNode::event(int8_t severity, int16_t kind, int8_t leg, const std::string& text) {
  publish(lcm_, "EVENT",
          make_event(severity, kind, leg, opt_.name, sup_.tick(), sup_.tick() * opt_.walk.dt, text, clock_()));
}

namespace {
bool same_input(const DriverInput& a, const DriverInput& b) {
  return a.kind == b.kind && a.gait == b.gait && a.vx == b.vx && a.vy == b.vy && a.wz == b.wz && a.speed == b.speed &&
         a.heading == b.heading;
}
}  // namespace

bool SupervisorNode::accept(const DriverInput& in, int8_t source, int64_t seq, const std::string& who) {
  if (in.kind == DriverInput::Kind::Motion && opt_.containment &&
      (faulty_mask() != 0 || (sup_.containment() && !safe_stop_))) {
    // containment: no motion while a leg is missing (docs/fault_tolerance.md)
    ++rejected_;
    std::string legs;
    for (int i = 0; i < kNumLegs; ++i)
      if (faulty_[i]) legs += (legs.empty() ? "" : ", ") + std::to_string(i + 1);
    const std::string text =
        who + ": motion refused " +
        (legs.empty() ? std::string("until the vehicle stands (safe stop)")
                      : "while leg " + legs +
                            " is faulty (stop and reset are accepted; walking resumes once every leg is ready)");
    const std::string key = legs + "|" + std::to_string(in.vx) + std::to_string(in.vy) + std::to_string(in.wz) +
                            std::to_string(in.speed) + std::to_string(in.heading);
    if (key != last_refused_) event(event_t::SEV_WARNING, event_t::KIND_COMMAND_REJECTED, 0, text);
    last_refused_ = key;
    return false;
  }
  if (in.kind == DriverInput::Kind::Motion && resume_pending_) resume_walking(who);
  // a console repeats its whole input at 20 Hz: a repeat of the active command changes nothing
  // (no new events, counts or resets), it only refreshes the sequence number
  if (in.kind != DriverInput::Kind::Reset && source == active_.source && same_input(in, active_raw_)) {
    active_.seq = seq;
    return true;
  }
  const Gait gait_now = pending_reset_ ? pending_gait_ : sup_.gait();
  if (in.kind != DriverInput::Kind::Reset && in.gait != gait_now) {
    ++rejected_;
    event(event_t::SEV_WARNING, event_t::KIND_COMMAND_REJECTED, 0,
          who + ": gait " + to_string(in.gait) + " while walking in " + to_string(gait_now) +
              ": a gait switch is accepted only with reset");
    return false;
  }
  const ClampResult c = clamp_to_driver_ranges(in);
  if (c.clamped) {
    ++clamped_;
    event(event_t::SEV_WARNING, event_t::KIND_COMMAND_CLAMPED, 0, who + ": " + c.reason);
  }
  if (in.kind == DriverInput::Kind::Reset) {
    pending_reset_ = true;
    pending_gait_ = in.gait;
    event(event_t::SEV_INFO, event_t::KIND_RESET, 0, who + ": reset, gait " + to_string(in.gait));
  } else if (in.kind == DriverInput::Kind::Stop) {
    event(event_t::SEV_INFO, event_t::KIND_STOP, 0, who + ": stop");
  }
  active_ = ActiveInput{c.input, source, seq, c.clamped};
  active_raw_ = in;
  return true;
}

void SupervisorNode::start() {
  if (started_) return;
  started_ = true;
  event(event_t::SEV_INFO, event_t::KIND_RUN_STARTED, 0,
        "run started: gait " + std::string(to_string(opt_.gait)) + ", dt " + std::to_string(opt_.walk.dt) + " s");
  run_tick();
}

void SupervisorNode::run_tick() {
  // scenario playback: tick k uses the command active at (k-1) dt
  const int64_t k = sup_.tick() + 1;
  const double t_prev = static_cast<double>(k - 1) * opt_.walk.dt;
  while (!live_ && next_command_ < opt_.commands.size() && opt_.commands[next_command_].t <= t_prev + 1e-9) {
    const ScenarioCommand& c = opt_.commands[next_command_++];
    accept(c.input, body_state_t::SOURCE_SCENARIO, c.index + 1, "scenario command " + std::to_string(c.index));
  }
  DriverInput in = active_.input;
  if (pending_reset_) {  // a reset happens once, in the tick where it becomes active
    in = DriverInput{};
    in.kind = DriverInput::Kind::Reset;
    in.gait = pending_gait_;
    pending_reset_ = false;
  }
  // a faulty leg that did not answer the last tick: its actuators hold, its foot moves with the body
  // (a late but valid state is a setpoint too: such a leg is not locked)
  for (int i = 0; i < kNumLegs; ++i)
    if (started_ && sup_.tick() > 0 && faulty_[i] && !leg_in_[i] && !state_heard_[i]) sup_.set_locked(i + 1);
  state_heard_.fill(false);
  last_ = sup_.step(in);
  if (active_.input.kind == DriverInput::Kind::Reset) active_.input.kind = DriverInput::Kind::Stop;
  leg_in_.fill(false);
  acks_in_.clear();
  replies_in_ = false;
  complete_ = false;
  tick_started_us_ = monotonic_us();
  publish(lcm_, "LEG_COMMAND", make_leg_command(last_, sup_, clock_()));
}

void SupervisorNode::on_leg_state(int leg, const leg_state_t& m) {
  const int i = leg - 1;
  std::string why;
  auto st = foot_state_from(m, &why);
  if (st && m.leg != leg) why = "leg " + std::to_string(m.leg) + " on " + leg_state_channel(leg), st.reset();
  // Joints beyond the mechanical limits that the leg itself reports (WARN_JOINT_LIMIT) are the
  // truth about a foot the gait has taken out of its volume: a warning in BODY_STATE, not a leg
  // fault. Beyond the limits without that warning, the state contradicts itself: invalid.
  if (st && !(m.warnings & leg_state_t::WARN_JOINT_LIMIT) &&
      !joint_limits(leg).within(JointValues{m.d1, m.d2, m.theta}, 1e-3))
    why = "joints beyond the mechanical limits (d1 " + std::to_string(m.d1) + ", d2 " + std::to_string(m.d2) +
          ", theta " + std::to_string(m.theta) + ") that the leg does not report",
    st.reset();
  if (st && m.tick > sup_.tick())
    why = "tick " + std::to_string(m.tick) + " is ahead of the supervisor's " + std::to_string(sup_.tick()), st.reset();
  if (st && m.tick < sup_.leg(leg).tick)
    why = "tick " + std::to_string(m.tick) + " is older than its last state's " + std::to_string(sup_.leg(leg).tick),
    st.reset();
  if (!st) {
    ++counters_.rejected;
    if (!faulty_[i] && started_) declare_fault(leg, "invalid state: " + why);
    if (faulty_[i]) good_[i] = 0;
    return;
  }
  state_heard_[i] = true;
  if (grace_until_[i] > 0 && m.tick >= grace_tick_[i]) {
    grace_until_[i] = 0;  // the missed state came within the grace: late, alive
    missed_[i] = opt_.miss_limit - 1;
    ++graced_;
  }
  if (m.tick != sup_.tick()) {
    // late: newer than what we have, so it replaces the last good one; else stale
    if (m.tick > sup_.leg(leg).tick) sup_.update_leg(leg, *st, m.tick);
    if (faulty_[i]) good_[i] = 0, wait_leg_[i] = true;
    return;
  }
  if (leg_in_[i]) return;  // duplicate
  sup_.update_leg(leg, *st, m.tick);
  leg_in_[i] = true;
  leg_warnings_[i] = m.warnings;
  missed_[i] = 0;
  if (faulty_[i]) {
    wait_leg_[i] = true;
    good_[i] = st->sub == SubPhase::Support ? good_[i] + 1 : 0;
    // ready: in support and on time for 100 ms (at least 2 ticks) in a row
    if (good_[i] >= std::max<int64_t>(2, std::llround(std::ceil(0.1 / opt_.walk.dt - 1e-9)))) recover(leg);
  }
  check_complete();
}

void SupervisorNode::on_event(const event_t& m) {
  if (m.leg < 1 || m.leg > kNumLegs || get_text(m.process) == opt_.name) return;
  const int i = m.leg - 1;
  if (m.kind == event_t::KIND_FAULT_INJECTED || m.kind == event_t::KIND_PROCESS_DIED) {
    if (!faulty_[i] && inject_tick_[i] < 0) inject_tick_[i] = sup_.tick(), inject_utime_[i] = m.utime;
  } else if (m.kind == event_t::KIND_PROCESS_RESTARTED) {
    restart_tick_[i] = sup_.tick(), restart_utime_[i] = m.utime;
  }
}

void SupervisorNode::on_heartbeat(const heartbeat_t& h) {
  const std::string name = get_text(h.name);
  heard_.insert(name);
  if (name.size() == 4 && name.compare(0, 3, "leg") == 0 && name[3] >= '1' && name[3] <= '6') {
    const int i = name[3] - '1';
    hb_last_us_[i] = monotonic_us();
    hb_pid_[i] = h.pid;
  }
}

int SupervisorNode::faulty_mask() const {
  int mask = 0;
  for (int i = 0; i < kNumLegs; ++i)
    if (faulty_[i]) mask |= 1 << i;
  return mask;
}

void SupervisorNode::miss(int leg, const std::string& why, bool at_once) {
  const int i = leg - 1;
  if (faulty_[i]) {
    // a silent faulty leg (run_tick() locks its foot to the body)
    good_[i] = 0;
    wait_leg_[i] = false;
    return;
  }
  if (at_once) {
    declare_fault(leg, why);
    return;
  }
  if (++missed_[i] < opt_.miss_limit || grace_until_[i] > 0) return;
  if (opt_.realtime) {
    // the N-th miss: the state of this tick still has half a tick to come (a process that was
    // descheduled for two ticks is late, not dead); a dead leg is declared then
    grace_until_[i] = monotonic_us() + period_us_ / 2;
    grace_tick_[i] = sup_.tick();
    return;
  }
  declare_fault(leg, std::to_string(missed_[i]) + " consecutive states missed");
}

void SupervisorNode::set_latency(event_t& e, int64_t since_tick, int64_t since_utime) const {
  // wall clock in the process set when the start is a time; simulated time in asv_sim and for
  // spans of the walking itself (time to standstill, to the resume)
  e.latency_ticks = sup_.tick() - since_tick;
  e.latency_s =
      opt_.external_clock || since_utime < 0 ? e.latency_ticks * opt_.walk.dt : (e.utime - since_utime) * 1e-6;
}

void SupervisorNode::declare_fault(int leg, const std::string& why) {
  const int i = leg - 1;
  if (faulty_[i]) return;
  faulty_[i] = true;
  missed_[i] = 0, good_[i] = 0, wait_leg_[i] = false;
  grace_until_[i] = 0;
  fault_tick_[i] = sup_.tick();
  event_t e = make_event(event_t::SEV_ERROR, event_t::KIND_LEG_FAULT, static_cast<int8_t>(leg), opt_.name, sup_.tick(),
                         sup_.tick() * opt_.walk.dt, "", clock_());
  std::string lat;
  if (inject_tick_[i] >= 0) {
    set_latency(e, inject_tick_[i], inject_utime_[i]);
    lat = ", " + std::to_string(e.latency_ticks) + " ticks (" + std::to_string(std::llround(e.latency_s * 1000.0)) +
          " ms) after the injection";
  }
  const bool first = fault_start_tick_ < 0;
  if (opt_.containment && first) {
    sup_.begin_containment();
    fault_start_tick_ = sup_.tick();
    safe_stop_ = false;
  }
  resume_pending_ = false;
  set_text(e.text, "leg " + std::to_string(leg) + " faulty: " + why + lat +
                       (opt_.containment ? (first ? "; stopping: zero rates, phases frozen, every leg holds" : "")
                                         : "; containment disabled (--no-containment): walking on"));
  publish(lcm_, "EVENT", e);
}

void SupervisorNode::recover(int leg) {
  const int i = leg - 1;
  faulty_[i] = false;
  good_[i] = 0, missed_[i] = 0;
  event_t e = make_event(event_t::SEV_INFO, event_t::KIND_LEG_RECOVERED, static_cast<int8_t>(leg), opt_.name,
                         sup_.tick(), sup_.tick() * opt_.walk.dt, "", clock_());
  std::string lat;
  if (restart_tick_[i] >= 0) {
    set_latency(e, restart_tick_[i], restart_utime_[i]);
    lat = " " + std::to_string(std::llround(e.latency_s * 1000.0)) + " ms after its restart";
  }
  set_text(e.text, "leg " + std::to_string(leg) + " ready again" + lat + " (faulty since tick " +
                       std::to_string(fault_tick_[i]) + ")");
  publish(lcm_, "EVENT", e);
  inject_tick_[i] = inject_utime_[i] = restart_tick_[i] = restart_utime_[i] = -1;
  if (faulty_mask() != 0 || !sup_.containment()) {
    if (faulty_mask() == 0) fault_start_tick_ = -1;
    return;
  }
  resume_pending_ = true;
  if (opt_.auto_resume && safe_stop_) {
    resume_walking("--auto-resume");
  } else {
    event(event_t::SEV_INFO, event_t::KIND_LEG_RECOVERED, 0,
          std::string("every leg is ready: ") +
              (opt_.auto_resume ? "walking resumes" : "the next motion command resumes walking") +
              (safe_stop_ ? "" : " once the vehicle stands"));
  }
}

void SupervisorNode::resume_walking(const std::string& why) {
  resume_pending_ = false;
  const int64_t since = fault_start_tick_;
  fault_start_tick_ = -1;
  last_refused_.clear();
  sup_.resume();
  event_t e = make_event(
      event_t::SEV_INFO, event_t::KIND_WALKING_RESUMED, 0, opt_.name, sup_.tick(), sup_.tick() * opt_.walk.dt,
      "walking resumed (" + why + "): the tripod of leg " + std::to_string(sup_.resume_leg()) + " lifts first",
      clock_());
  if (since >= 0) set_latency(e, since, -1);
  publish(lcm_, "EVENT", e);
}

void SupervisorNode::check_safe_stop() {
  if (!sup_.containment() || safe_stop_ || fault_start_tick_ < 0) return;
  const SupervisorTick& tk = last_;
  if (tk.rates.trans.norm() > kStandstillRate || tk.rates.rot.norm() > kStandstillRate) return;
  for (int i = 0; i < kNumLegs; ++i)
    if (!faulty_[i] && sup_.leg(i + 1).state.sub != SubPhase::Support) return;
  safe_stop_ = true;
  const double margin = sup_.stability_margin(faulty_mask());
  event_t e = make_event(event_t::SEV_WARNING, event_t::KIND_SAFE_STOP, 0, opt_.name, sup_.tick(),
                         sup_.tick() * opt_.walk.dt, "", clock_());
  set_latency(e, fault_start_tick_, -1);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f", margin);
  set_text(e.text, "safe stop " + std::to_string(e.latency_ticks) + " ticks after the fault: stability margin " + buf +
                       " m over the remaining support" +
                       (margin <= 0.0 ? " (NEGATIVE: the remaining feet leave no stable triangle)" : ""));
  publish(lcm_, "EVENT", e);
  if (resume_pending_ && opt_.auto_resume && faulty_mask() == 0) resume_walking("--auto-resume");
}

void SupervisorNode::on_ack(const tick_ack_t& m) {
  if (m.tick != sup_.tick()) return;
  const std::string node = get_text(m.node);
  for (const auto& n : opt_.ack_nodes)
    if (n == node) acks_in_.insert(node);
  check_complete();
}

void SupervisorNode::on_driver_command(const driver_command_t& m) {
  std::string why;
  const std::string who = "DRIVER_COMMAND from '" + get_text(m.source) + "' #" + std::to_string(m.seq);
  const auto in = driver_input_from(m, &why);
  if (!in) {
    ++rejected_;
    ++counters_.rejected;
    event(event_t::SEV_WARNING, event_t::KIND_COMMAND_REJECTED, 0, who + " rejected: " + why);
    return;
  }
  if (accept(*in, body_state_t::SOURCE_LIVE, m.seq, who) && !live_) {
    live_ = true;
    event(event_t::SEV_INFO, event_t::KIND_COMMAND_TAKEOVER, 0, who + " takes over from the scenario");
  }
}

void SupervisorNode::check_complete() {
  if (!replies_in_) {
    for (int i = 0; i < kNumLegs; ++i)
      if (!leg_in_[i] && required(i)) return;
    // the last awaited reply: its latency from LEG_COMMAND; realtime ends the tick at its boundary
    latency_us_.push_back(static_cast<int32_t>(std::min<int64_t>(monotonic_us() - tick_started_us_, INT32_MAX)));
    replies_in_ = true;
    if (opt_.realtime) return;
    publish_body_state();
  }
  if (opt_.realtime) return;
  if (acks_in_.size() < opt_.ack_nodes.size()) return;
  completed_ = sup_.tick();
  complete_ = true;
  if (opt_.external_clock) return;
  next_tick();
}

void SupervisorNode::next_tick() {
  if (finished_ || failed()) return;
  if (opt_.run_ticks > 0 && completed_ >= opt_.run_ticks) {
    finish();
    return;
  }
  run_tick();
}

void SupervisorNode::boundary() {
  if (complete_ || finished_ || failed()) return;
  if (replies_in_) {
    fail("tick " + std::to_string(sup_.tick()) + ": nothing more can arrive, still waiting for: " + waiting_for());
    return;
  }
  for (int i = 0; i < kNumLegs; ++i)
    if (!leg_in_[i]) miss(i + 1, "", false);
  replies_in_ = true;
  publish_body_state();
  check_complete();  // complete now when no acknowledgement is expected
}

void SupervisorNode::finish() {
  if (finished_) return;
  finished_ = true;
  std::string legs;
  for (int i = 0; i < kNumLegs; ++i)
    if (faulty_[i]) legs += (legs.empty() ? "" : ", ") + std::to_string(i + 1);
  if (!legs.empty()) unrecovered_ = "leg " + legs + " still faulty at the end of the run";
  event(unrecovered_.empty() ? event_t::SEV_INFO : event_t::SEV_ERROR, event_t::KIND_RUN_FINISHED, 0,
        "run finished after " + std::to_string(completed_) + " ticks" + (legs.empty() ? "" : ": " + unrecovered_));
}

void SupervisorNode::fail(const std::string& why) {
  if (!failure_.empty()) return;
  failure_ = why;
  event(event_t::SEV_ERROR, event_t::KIND_TIMEOUT, 0, why);
}

void SupervisorNode::poll(int64_t now) {
  if (finished_ || failed()) return;
  if (created_us_ < 0) created_us_ = now;
  if (!started_) {
    std::string missing;
    for (const auto& n : opt_.wait_for)
      if (!heard_.count(n)) missing += (missing.empty() ? "" : ", ") + n;
    if (missing.empty()) {
      start();
      next_boundary_us_ = now + period_us_;
    } else if (now - created_us_ > opt_.start_timeout_us) {
      fail("no heartbeat within " + std::to_string(opt_.start_timeout_us / 1000000.0).substr(0, 4) +
           " s from: " + missing);
    }
    return;
  }
  for (int i = 0; i < kNumLegs; ++i)
    if (grace_until_[i] > 0 && now >= grace_until_[i]) {
      grace_until_[i] = 0;
      declare_fault(i + 1, std::to_string(opt_.miss_limit) + " consecutive states missed");
    }
  // a leg heard once whose heartbeat stopped
  for (int i = 0; i < kNumLegs; ++i)
    if (!faulty_[i] && hb_last_us_[i] >= 0 && now - hb_last_us_[i] > opt_.heartbeat_timeout_us)
      declare_fault(i + 1, "no HEARTBEAT for " + std::to_string((now - hb_last_us_[i]) / 1000) + " ms");
  if (opt_.realtime) {
    if (now >= next_boundary_us_) realtime_boundary(now);
  } else if (opt_.reply_timeout_us > 0 && now - tick_started_us_ > opt_.reply_timeout_us) {
    if (replies_in_) {
      fail("tick " + std::to_string(sup_.tick()) + ": no reply within " + std::to_string(opt_.reply_timeout_us / 1000) +
           " ms from: " + waiting_for());
      return;
    }
    // lockstep: a leg that has not answered for the timeout is faulty; the tick goes on without it
    const std::string ms = std::to_string(opt_.reply_timeout_us / 1000);
    for (int i = 0; i < kNumLegs; ++i)
      if (!leg_in_[i] && required(i)) miss(i + 1, "no state within " + ms + " ms (lockstep)", true);
    tick_started_us_ = now;  // the acknowledgements get their own timeout
    check_complete();
  }
}

int64_t SupervisorNode::wakeup() const {
  if (!started_ || finished_) return 0;
  if (opt_.realtime) {
    int64_t w = next_boundary_us_;
    for (int64_t g : grace_until_)
      if (g > 0) w = std::min(w, g);
    return w;
  }
  return opt_.reply_timeout_us > 0 ? tick_started_us_ + opt_.reply_timeout_us + 1 : 0;
}

void SupervisorNode::realtime_boundary(int64_t now) {
  int late = 0, healthy = 0;
  for (int i = 0; i < kNumLegs; ++i) {
    healthy += !faulty_[i];
    late += !leg_in_[i] && !faulty_[i];
  }
  // Common mode: when two or more (and a third or more) of the healthy legs are late together, the
  // platform stalled (a VM losing its CPUs, the supervisor descheduled), not one leg: those misses
  // count as late states but not towards a leg fault, for at most 100 ms; dead processes are also
  // caught by their heartbeat (docs/fault_tolerance.md).
  const bool common = late >= 2 && 3 * late >= healthy;
  common_streak_ = common ? common_streak_ + 1 : 0;
  bool excuse = common && common_streak_ * opt_.walk.dt <= 0.1 + 1e-9;
  if (excuse) ++common_mode_ticks_;
  // A tick whose LEG_COMMAND went out late (the supervisor itself was descheduled) left the legs
  // less than 90 % of a tick to answer: its late states are counted, but are not misses.
  if (late && now - tick_started_us_ < period_us_ * 9 / 10) {
    excuse = true;
    ++short_ticks_;
  }
  for (int i = 0; i < kNumLegs; ++i)
    if (!leg_in_[i] && (faulty_[i] || !excuse)) miss(i + 1, "", false);
  if (late) {
    late_leg_states_ += late;
    ++late_ticks_;
  }
  publish_body_state();
  completed_ = sup_.tick();
  if (opt_.run_ticks > 0 && completed_ >= opt_.run_ticks) {
    finish();
    return;
  }
  run_tick();
  next_boundary_us_ += period_us_;
  if (next_boundary_us_ <= now) {  // fell behind by a whole tick: count it, keep the rate from now
    overruns_ += 1 + (now - next_boundary_us_) / period_us_;
    next_boundary_us_ = now + period_us_;
  }
}

std::string SupervisorNode::stats_json() const {
  nlohmann::json j;
  j["clock"] = opt_.realtime ? "realtime" : "lockstep";
  j["dt_s"] = opt_.walk.dt;
  j["ticks"] = completed_;
  j["late_leg_states"] = late_leg_states_;
  j["late_ticks"] = late_ticks_;
  j["late_tick_share"] = completed_ ? static_cast<double>(late_ticks_) / completed_ : 0.0;
  j["overruns"] = overruns_;
  j["common_mode_late_ticks"] = common_mode_ticks_;
  j["short_ticks_with_late_states"] = short_ticks_;
  j["misses_forgiven_in_grace"] = graced_;
  std::vector<int32_t> v = latency_us_;
  std::sort(v.begin(), v.end());
  auto q = [&](double p) { return v.empty() ? 0 : v[std::min(v.size() - 1, static_cast<std::size_t>(p * v.size()))]; };
  j["reply_latency_us"] = {{"samples", v.size()}, {"p50", q(0.5)}, {"p99", q(0.99)}, {"max", v.empty() ? 0 : v.back()}};
  j["commands_clamped"] = clamped_;
  j["commands_rejected"] = rejected_;
  j["failure"] = failure_;
  j["unrecovered"] = unrecovered_;
  return j.dump(2);
}

void SupervisorNode::publish_body_state() {
  body_state_t b{};
  const SupervisorTick& tk = last_;
  b.utime = clock_();
  b.tick = tk.tick;
  b.t = tk.t;
  b.dt = opt_.walk.dt;
  b.run_ticks = static_cast<int32_t>(opt_.run_ticks);
  b.gait = to_lcm(tk.gait);
  b.wave_direction = tk.direction == WaveDirection::Forward ? body_state_t::DIR_FORWARD : body_state_t::DIR_BACKWARD;
  b.position[0] = tk.pose.position.x(), b.position[1] = tk.pose.position.y(), b.position[2] = tk.pose.position.z();
  b.euler[0] = tk.pose.roll, b.euler[1] = tk.pose.pitch, b.euler[2] = tk.pose.yaw;
  for (int i = 0; i < 3; ++i) {
    b.ordered_rates[i] = tk.ordered.trans[i];
    b.ordered_rates[3 + i] = tk.ordered.rot[i];
    b.rates[i] = tk.rates.trans[i];
    b.rates[3 + i] = tk.rates.rot[i];
    b.earth_velocity[i] = tk.earth_velocity[i];
  }
  const DriverInput& in = active_.input;
  b.input_source = active_.source;
  b.input_seq = active_.seq;
  b.input_vx = in.vx, b.input_vy = in.vy, b.input_wz = in.wz;
  b.input_speed = in.speed, b.input_heading = in.heading;
  b.input_stop = in.kind != DriverInput::Kind::Motion;
  b.period = tk.period;
  b.body_phase = tk.body_phase;
  check_safe_stop();
  b.stability_margin = sup_.stability_margin(faulty_mask());
  b.supporting_legs = static_cast<int8_t>(sup_.supporting_mask());
  b.faulty_legs = static_cast<int8_t>(faulty_mask());
  b.late_leg_states = late_leg_states_;
  b.clamped_commands = clamped_;
  b.rejected_commands = rejected_;
  int32_t w = 0;
  if (tk.warn_cwv) w |= body_state_t::WARN_OUTSIDE_CWV;
  if (tk.warn_decel) w |= body_state_t::WARN_DECELERATION;
  if (active_.clamped) w |= body_state_t::WARN_CLAMPED;
  for (int i = 0; i < kNumLegs; ++i)
    if (!leg_in_[i] && !faulty_[i]) w |= body_state_t::WARN_LEG_LATE;
  if (b.stability_margin <= 0.0) w |= body_state_t::WARN_UNSTABLE;
  for (int32_t lw : leg_warnings_) {
    if (lw & leg_state_t::WARN_JOINT_LIMIT) w |= body_state_t::WARN_JOINT_LIMIT;
    if (lw & leg_state_t::WARN_IK_DOMAIN) w |= body_state_t::WARN_IK_DOMAIN;
  }
  b.warnings = w;
  const bool moving = tk.rates.trans.head<2>().norm() > 1e-4 || std::abs(tk.rates.rot.z()) > 1e-4;
  const bool ordered_motion =
      in.kind == DriverInput::Kind::Motion && (in.vx != 0.0 || in.vy != 0.0 || in.wz != 0.0 || in.speed != 0.0);
  b.mode = (moving || ordered_motion) ? body_state_t::MODE_WALKING : body_state_t::MODE_STANDING;
  if (sup_.containment())
    b.mode = safe_stop_ ? body_state_t::MODE_SAFE_STOP : body_state_t::MODE_FAULT;
  else if (faulty_mask())
    b.mode = body_state_t::MODE_FAULT;
  publish(lcm_, "BODY_STATE", b);
}

std::string SupervisorNode::waiting_for() const {
  std::string s;
  for (int i = 0; i < kNumLegs; ++i)
    if (!leg_in_[i] && required(i) && !replies_in_) s += (s.empty() ? "" : ", ") + leg_state_channel(i + 1);
  for (const auto& n : opt_.ack_nodes)
    if (!acks_in_.count(n)) s += (s.empty() ? "" : ", ") + std::string("TICK_ACK from ") + n;
  return s;
}

}  // namespace asv
