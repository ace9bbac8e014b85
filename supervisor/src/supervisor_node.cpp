#include "asv/supervisor_node.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "asv/event_t.hpp"
#include "asv/heartbeat_t.hpp"
#include "asv/law_state_t.hpp"
#include "asv/leg_command_t.hpp"
#include "asv/legbus/canopen.hpp"
#include "asv/legbus/codec.hpp"
#include "asv/legbus/e2e.hpp"
#include "asv/messages.hpp"
#include "asv/process.hpp"
#include "asv/supervisor_terrain.hpp"

namespace asv {

namespace {
// The detector's configuration from the supervisor's options; the realtime allowances, the
// recovery time and the standstill rates keep their defaults (docs/fault_tolerance.md).
FaultDetectorConfig fault_config(const SupervisorOptions& o) {
  FaultDetectorConfig c;
  c.dt = o.walk.dt;
  c.realtime = o.realtime;
  c.miss_limit = o.miss_limit;
  c.heartbeat_timeout_us = o.heartbeat_timeout_us;
  c.containment = o.containment;
  c.auto_resume = o.auto_resume;
  return c;
}
}  // namespace

SupervisorOptions supervisor_options(const Scenario& sc) {
  SupervisorOptions so;
  so.walk.dt = sc.dt;
  so.walk.working_volume = sc.working_volume;
  so.walk.min_period = sc.min_period;
  so.walk.decel_factors = sc.decel_factors;
  so.walk.period_law = sc.period_law;
  so.walk.steering_law = sc.steering_law;
  so.walk.steering_centroid = sc.steering_centroid;  // docs/dynamics.md "The FTL turn"
  so.walk.creep = sc.creep;                          // docs/creep.md
  so.dynamics = sc.dynamics;                         // docs/dynamics.md
  so.walk.zmp = sc.zmp;                              // decel_law, stability, zmp_margin_min (docs/dynamics.md)
  so.gait = sc.gait;
  so.commands = sc.commands;
  so.run_ticks = sc.ticks();
  so.auto_resume = sc.auto_resume;
  apply_scenario_terrain(sc, so.walk);  // docs/terrain.md "The controller on terrain" (supervisor_terrain.cpp)
  return so;
}

SupervisorNode::SupervisorNode(TransportRef transport, SupervisorOptions options, Clock clock)
    : lcm_(std::move(transport)),
      opt_(std::move(options)),
      clock_(std::move(clock)),
      subs_(lcm_, counters_),
      sup_(opt_.walk, opt_.gait),
      det_(fault_config(opt_)) {
  active_.input.kind = DriverInput::Kind::Stop;
  active_.input.gait = opt_.gait;
  for (int leg = 1; leg <= kNumLegs; ++leg)
    subs_.on<leg_state_t>(leg_state_channel(leg),
                          [this, leg](const leg_state_t& m, const std::string&) { on_leg_state(leg, m); });
  subs_.on<event_t>("EVENT", [this](const event_t& m, const std::string&) { on_event(m); });
  subs_.on<tick_ack_t>("TICK_ACK", [this](const tick_ack_t& m, const std::string&) { on_ack(m); });
  subscribe_driver_commands();  // DRIVER_COMMAND (signed with a command key: supervisor_auth.cpp)
  subs_.on<heartbeat_t>("HEARTBEAT", [this](const heartbeat_t& h, const std::string&) { on_heartbeat(h); });
  if (opt_.rebuild) subscribe_rebuild();  // a restarted supervisor (supervisor_rebuild.cpp)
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
  if (in.kind == DriverInput::Kind::Motion && det_.refuses_motion()) {
    // containment: no motion while a leg is missing (docs/fault_tolerance.md)
    ++rejected_;
    std::string legs;
    for (int leg = 1; leg <= kNumLegs; ++leg)
      if (det_.leg(leg).faulty) legs += (legs.empty() ? "" : ", ") + std::to_string(leg);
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
  if (in.kind == DriverInput::Kind::Motion) {
    det_.motion_command(who);  // resumes walking when every leg is ready
    report(det_.take_notices());
  }
  // a console repeats its whole input at 20 Hz: a repeat of the active command changes nothing
  // (no new events, counts or resets), it only refreshes the sequence number
  if (in.kind != DriverInput::Kind::Reset && source == active_.source && same_input(in, active_raw_)) {
    active_.seq = seq;
    return true;
  }
  const Gait gait_now = pending_reset_ ? pending_gait_ : sup_.gait();
  if (in.kind != DriverInput::Kind::Reset && command_gait(in.gait) != command_gait(gait_now)) {  // creep: FTL steering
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
    if (estop_standing_) {  // the operator's reset releases the ESTOP (docs/legbus.md "ESTOP")
      send_nmt_all(false);
      estop_standing_ = false;
      event(event_t::SEV_INFO, event_t::KIND_ESTOP, 0,
            who + ": ESTOP released: NMT start all nodes on " + bus_list() +
                "; walking resumes once every leg has recovered and a motion command comes");
    }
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
  if (opt_.rebuild && !rebuild_step()) return;  // a restarted supervisor (supervisor_rebuild.cpp)
  started_ = true;
  if (rebuilt()) {
    if (!opt_.external_clock) run_tick();
    return;
  }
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
  const int locked = det_.silent_faulty_mask();
  for (int i = 0; i < kNumLegs; ++i)
    if (locked & (1 << i)) sup_.set_locked(i + 1);
  last_ = sup_.step(in);
  if (active_.input.kind == DriverInput::Kind::Reset) active_.input.kind = DriverInput::Kind::Stop;
  acks_in_.clear();
  replies_in_ = false;
  complete_ = false;
  unheld_.fill(false);
  tick_started_us_ = monotonic_us();
  tick_begun_us_ = tick_started_us_;
  det_.begin_tick(sup_.tick(), tick_started_us_);
  publish(lcm_, "LEG_COMMAND", make_leg_command(last_, sup_, clock_()));
}

void SupervisorNode::on_leg_state(int leg, const leg_state_t& m) {
  // a restarted supervisor has no tick yet: the legs' states rebuild it (supervisor_rebuild.cpp), checked there
  if (opt_.rebuild && !started_) return rebuild_leg_state(leg, m);
  if (!admit_leg_state(leg, m)) return;  // hostile input (supervisor_input.cpp)
  // the detector checks the state (check_leg_state: the one check of a leg state) and decides
  const LegStateVerdict v = det_.on_leg_state(leg, leg_state_sample(m), sup_.leg(leg).tick);
  if (v.rejected)
    counters_.reject(leg_state_finite(m) ? input_rejections_t::REASON_OUT_OF_RANGE
                                         : input_rejections_t::REASON_NON_FINITE);
  if (v.update) sup_.update_leg(leg, v.state, m.tick);
  report(det_.take_notices());
  if (v.on_time) check_complete();
}

void SupervisorNode::on_event(const event_t& m) {
  if (!admit_event(m)) return;  // hostile input (supervisor_input.cpp)
  // only the launcher (the process set) and asv_sim inject, kill and restart (docs/security.md)
  const std::string who = get_text(m.process);
  if (m.leg < 1 || m.leg > kNumLegs || (who != "launcher" && who != "sim")) return;
  if (m.kind == event_t::KIND_FAULT_INJECTED || m.kind == event_t::KIND_PROCESS_DIED)
    det_.injection(m.leg, m.utime);
  else if (m.kind == event_t::KIND_PROCESS_RESTARTED)
    det_.restart(m.leg, m.utime);
}

void SupervisorNode::on_heartbeat(const heartbeat_t& h) {
  if (!admit_heartbeat(h)) return;  // hostile input (supervisor_input.cpp)
  const std::string name = get_text(h.name);
  heard_.insert(name);
  note_participant(name, h.pid);  // supervisor_ack_gap.cpp
  if (name.size() == 4 && name.compare(0, 3, "leg") == 0 && name[3] >= '1' && name[3] <= '6')
    det_.heartbeat(name[3] - '0', h.pid, monotonic_us());
}

void SupervisorNode::set_latency(event_t& e, int64_t since_tick, int64_t since_utime) const {
  // wall clock in the process set when the start is a time; simulated time in asv_sim and for
  // spans of the walking itself (time to standstill, to the resume)
  e.latency_ticks = sup_.tick() - since_tick;
  e.latency_s =
      opt_.external_clock || since_utime < 0 ? e.latency_ticks * opt_.walk.dt : (e.utime - since_utime) * 1e-6;
}

void SupervisorNode::report(const std::vector<FaultNotice>& notices) {
  for (const FaultNotice& n : notices) {
    const auto leg = static_cast<int8_t>(n.leg);
    const double t = sup_.tick() * opt_.walk.dt;
    switch (n.kind) {
      case FaultNotice::Kind::LegFault: {
        event_t e =
            make_event(event_t::SEV_ERROR, event_t::KIND_LEG_FAULT, leg, opt_.name, sup_.tick(), t, "", clock_());
        std::string lat;
        if (n.since_tick >= 0) {
          set_latency(e, n.since_tick, n.since_utime);
          lat = ", " + std::to_string(e.latency_ticks) + " ticks (" +
                std::to_string(std::llround(e.latency_s * 1000.0)) + " ms) after the injection";
        }
        if (n.begins_containment) sup_.begin_containment();
        set_text(e.text,
                 "leg " + std::to_string(n.leg) + " faulty: " + n.cause + lat +
                     (opt_.containment
                          ? (n.begins_containment ? "; stopping: zero rates, phases frozen, every leg holds" : "")
                          : "; containment disabled (--no-containment): walking on"));
        publish(lcm_, "EVENT", e);
        break;
      }
      case FaultNotice::Kind::LegRecovered: {
        event_t e =
            make_event(event_t::SEV_INFO, event_t::KIND_LEG_RECOVERED, leg, opt_.name, sup_.tick(), t, "", clock_());
        std::string lat;
        if (n.since_tick >= 0) {
          set_latency(e, n.since_tick, n.since_utime);
          lat = " " + std::to_string(std::llround(e.latency_s * 1000.0)) + " ms after its restart";
        }
        set_text(e.text, "leg " + std::to_string(n.leg) + " ready again" + lat + " (faulty since tick " +
                             std::to_string(n.fault_tick) + ")");
        publish(lcm_, "EVENT", e);
        break;
      }
      case FaultNotice::Kind::EveryLegReady:
        event(event_t::SEV_INFO, event_t::KIND_LEG_RECOVERED, 0,
              std::string("every leg is ready: ") +
                  (opt_.auto_resume ? "walking resumes" : "the next motion command resumes walking") +
                  (n.standing ? "" : " once the vehicle stands"));
        break;
      case FaultNotice::Kind::SafeStop: {
        const double margin = sup_.stability_margin(det_.faulty_mask());
        event_t e =
            make_event(event_t::SEV_WARNING, event_t::KIND_SAFE_STOP, 0, opt_.name, sup_.tick(), t, "", clock_());
        set_latency(e, n.since_tick, -1);
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.3f", margin);
        set_text(e.text, "safe stop " + std::to_string(e.latency_ticks) + " ticks after the fault: stability margin " +
                             buf + " m over the remaining support" +
                             (margin <= 0.0 ? " (NEGATIVE: the remaining feet leave no stable triangle)" : ""));
        publish(lcm_, "EVENT", e);
        break;
      }
      case FaultNotice::Kind::WalkingResumed: {
        last_refused_.clear();
        sup_.resume();
        event_t e = make_event(event_t::SEV_INFO, event_t::KIND_WALKING_RESUMED, 0, opt_.name, sup_.tick(), t,
                               "walking resumed (" + n.cause + "): the tripod of leg " +
                                   std::to_string(sup_.resume_leg()) + " lifts first",
                               clock_());
        if (n.since_tick >= 0) set_latency(e, n.since_tick, -1);
        publish(lcm_, "EVENT", e);
        break;
      }
    }
  }
}

void SupervisorNode::on_ack(const tick_ack_t& m) {
  if (!admit_ack(m)) return;  // hostile input (supervisor_input.cpp)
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
    counters_.reject(input_rejections_t::REASON_NON_FINITE);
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
    if (!det_.replies_complete()) return;
    // the last awaited reply: its latency from LEG_COMMAND; realtime ends the tick at its boundary
    // the newest kLatencySamples ticks only: a run of hours must not grow (docs/reliability.md "Soak")
    const auto lat = static_cast<int32_t>(std::min<int64_t>(monotonic_us() - tick_started_us_, INT32_MAX));
    if (latency_us_.size() < kLatencySamples)
      latency_us_.push_back(lat);
    else
      latency_us_[static_cast<std::size_t>(latency_n_ % kLatencySamples)] = lat;
    ++latency_n_;
    replies_in_ = true;
    if (opt_.realtime) return;
    tick_processed();
  }
  if (opt_.realtime) return;
  if (!acks_complete()) return;  // supervisor_ack_gap.cpp
  completed_ = sup_.tick();
  complete_ = true;
  if (opt_.external_clock) return;
  pace_next_tick();
}

void SupervisorNode::pace_next_tick() {
  if (opt_.min_tick_period_us > 0 && monotonic_us() < tick_begun_us_ + opt_.min_tick_period_us) {
    paced_due_us_ = tick_begun_us_ + opt_.min_tick_period_us;  // poll() begins it
    return;
  }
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
  det_.boundary();  // every leg that has not answered misses its state
  report(det_.take_notices());
  replies_in_ = true;
  tick_processed();
  check_complete();  // complete now when no acknowledgement is expected
}

void SupervisorNode::finish() {
  if (finished_) return;
  finished_ = true;
  std::string legs;
  for (int leg = 1; leg <= kNumLegs; ++leg)
    if (det_.leg(leg).faulty) legs += (legs.empty() ? "" : ", ") + std::to_string(leg);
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
  det_.poll(now);  // grace deadlines passed, heartbeats stopped
  report(det_.take_notices());
  if (paced_due_us_ >= 0) {  // lockstep, paced: the tick is complete; the next one waits for its time
    if (now < paced_due_us_) return;
    paced_due_us_ = -1;
    next_tick();
    return;
  }
  if (opt_.realtime) {
    if (now >= next_boundary_us_) realtime_boundary(now);
  } else if (opt_.reply_timeout_us > 0 && now - tick_started_us_ > opt_.reply_timeout_us) {
    if (replies_in_) {
      if (ack_gap(now)) return;  // a participant died: wait for its restart (supervisor_ack_gap.cpp)
      fail("tick " + std::to_string(sup_.tick()) + ": no reply within " + std::to_string(opt_.reply_timeout_us / 1000) +
           " ms from: " + waiting_for());
      return;
    }
    // lockstep: a leg that has not answered for the timeout is faulty; the tick goes on without it
    det_.reply_timeout("no state within " + std::to_string(opt_.reply_timeout_us / 1000) + " ms (lockstep)");
    report(det_.take_notices());
    tick_started_us_ = now;  // the acknowledgements get their own timeout
    check_complete();
  }
}

int64_t SupervisorNode::wakeup() const {
  if (!started_ || finished_) return 0;
  if (opt_.realtime) {
    const std::optional<int64_t> grace = det_.next_deadline();
    return grace ? std::min(next_boundary_us_, *grace) : next_boundary_us_;
  }
  if (paced_due_us_ >= 0) return paced_due_us_;
  return opt_.reply_timeout_us > 0 ? tick_started_us_ + opt_.reply_timeout_us + 1 : 0;
}

void SupervisorNode::realtime_boundary(int64_t now) {
  // silent legs miss, with the realtime allowances (docs/fault_tolerance.md)
  det_.realtime_boundary(now);
  report(det_.take_notices());
  tick_processed();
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
  const FaultStats& st = det_.stats();
  j["late_leg_states"] = st.late_leg_states;
  j["late_ticks"] = st.late_ticks;
  j["late_tick_share"] = completed_ ? static_cast<double>(st.late_ticks) / completed_ : 0.0;
  j["overruns"] = overruns_;
  j["common_mode_late_ticks"] = st.common_mode_ticks;
  j["short_ticks_with_late_states"] = st.short_ticks;
  j["misses_forgiven_in_grace"] = st.graced;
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

void SupervisorNode::tick_processed() {
  det_.tick_processed(last_.rates, sup_.supporting_mask());  // the safe stop (and --auto-resume)
  report(det_.take_notices());
  if (restart_hold_) restart_resume_check();  // supervisor_rebuild.cpp
  check_estop();
  publish_body_state();
}

// ------------------------------------------------------------------------------ the leg bus

void SupervisorNode::attach_leg_buses(std::vector<legbus::Bus*> buses, std::vector<std::string> names) {
  buses_ = std::move(buses);
  bus_names_ = std::move(names);
  bus_names_.resize(buses_.size());
}

std::string SupervisorNode::bus_list() const {
  std::string s;
  for (const auto& n : bus_names_) s += (s.empty() ? "" : ", ") + n;
  return (bus_names_.size() > 1 ? "buses " : "bus ") + s;
}

void SupervisorNode::service_buses() {
  for (std::size_t b = 0; b < buses_.size(); ++b) {
    bus_in_.clear();
    buses_[b]->receive(bus_in_);
    for (const auto& d : bus_in_) on_bus_frame(b, d.frame);
  }
}

void SupervisorNode::on_bus_frame(std::size_t bus, const legbus::CanFrame& f) {
  using namespace legbus;
  const FrameInfo info = classify(f);
  if (info.kind == FrameKind::kNmt) {
    // an ESTOP sent by another node (the drive console, a tool): it stands until the operator's reset
    const auto n = parse_nmt(f);
    if (n.ok() && n.value.command == NmtCommand::kStop && n.value.node == 0 && !estop_standing_) {
      estop_standing_ = true;
      event(event_t::SEV_ERROR, event_t::KIND_ESTOP, 0,
            "ESTOP heard on bus " + bus_names_[bus] +
                ": NMT stop all nodes from another node; every actuator holds until the operator's reset");
    }
    return;
  }
  if (info.kind != FrameKind::kSetpoint || !valid_leg(info.leg) || f.dlc != 8 || f.extended || f.remote) return;
  // a setpoint of the current tick (its E2E counter is the tick tag), intact (its CRC), without the hold bit
  if (e2e::counter_of(f) != e2e::tick_tag(sup_.tick())) return;
  if (!e2e::crc_ok(f)) return;
  const auto sp = decode_setpoint(f);
  if (sp.ok() && !sp.value.value.hold) unheld_[info.leg - 1] = true;
}

void SupervisorNode::check_estop() {
  if (buses_.empty()) return;
  service_buses();  // the setpoints of this tick went out before its feedback, so before its leg states
  for (int i = 0; i < kNumLegs; ++i) {
    unheld_ticks_[i] = last_.containment && unheld_[i] ? unheld_ticks_[i] + 1 : 0;
    if (unheld_ticks_[i] < opt_.estop_ticks || estop_standing_) continue;
    send_nmt_all(true);
    estop_standing_ = true;
    ++estops_sent_;
    event(event_t::SEV_ERROR, event_t::KIND_ESTOP, static_cast<int8_t>(i + 1),
          "ESTOP: NMT stop all nodes on " + bus_list() + ": leg " + std::to_string(i + 1) + "'s setpoints carry no " +
              "hold bit for " + std::to_string(unheld_ticks_[i]) +
              " ticks of the containment (LEG_COMMAND cannot stop its actuators); every actuator holds until the "
              "operator's reset");
  }
}

void SupervisorNode::send_nmt_all(bool stop) {
  const legbus::CanFrame f = stop ? legbus::make_estop() : legbus::make_nmt(legbus::NmtCommand::kStart, 0);
  for (legbus::Bus* b : buses_) b->send(f);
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
  b.stability_margin = sup_.stability_margin(faulty_mask());
  b.supporting_legs = static_cast<int8_t>(sup_.supporting_mask());
  b.faulty_legs = static_cast<int8_t>(det_.faulty_mask());
  b.late_leg_states = det_.stats().late_leg_states;
  b.clamped_commands = clamped_;
  b.rejected_commands = rejected_;
  int32_t w = 0;
  if (tk.warn_cwv) w |= body_state_t::WARN_OUTSIDE_CWV;
  if (tk.warn_decel) w |= body_state_t::WARN_DECELERATION;
  if (active_.clamped) w |= body_state_t::WARN_CLAMPED;
  if (det_.late_mask()) w |= body_state_t::WARN_LEG_LATE;
  if (b.stability_margin <= 0.0 || tk.zmp.unstable) w |= body_state_t::WARN_UNSTABLE;  // stability "zmp" too
  for (int leg = 1; leg <= kNumLegs; ++leg) {
    if (det_.leg(leg).warn_joint_limit) w |= body_state_t::WARN_JOINT_LIMIT;
    if (det_.leg(leg).warn_ik_domain) w |= body_state_t::WARN_IK_DOMAIN;
  }
  b.warnings = w;
  const bool moving = tk.rates.trans.head<2>().norm() > 1e-4 || std::abs(tk.rates.rot.z()) > 1e-4;
  const bool ordered_motion =
      in.kind == DriverInput::Kind::Motion && (in.vx != 0.0 || in.vy != 0.0 || in.wz != 0.0 || in.speed != 0.0);
  b.mode = (moving || ordered_motion) ? body_state_t::MODE_WALKING : body_state_t::MODE_STANDING;
  if (sup_.containment())
    b.mode = det_.safe_stop() ? body_state_t::MODE_SAFE_STOP : body_state_t::MODE_FAULT;
  else if (det_.faulty_mask())
    b.mode = body_state_t::MODE_FAULT;
  if (opt_.walk.period_law != PeriodLaw::Listing || opt_.walk.steering_law != SteeringLaw::Centroid) {
    // the non-default laws' figures (docs/trace_format.md "The law group"), only while one is on
    law_state_t l{};
    l.utime = b.utime, l.tick = b.tick, l.t = b.t;
    l.period_law = static_cast<int8_t>(opt_.walk.period_law);
    l.steering_law = static_cast<int8_t>(opt_.walk.steering_law);
    l.max_excursion = tk.law.max_excursion, l.objective = tk.law.objective;
    l.worst_leg = static_cast<int8_t>(tk.law.worst_leg), l.yaw_offset = tk.law.yaw_offset;
    l.predicted_margin = tk.law.predicted_margin, l.target_period = tk.law.target_period;
    publish(lcm_, "LAW_STATE", l);
  }
  if (opt_.dynamics) publish_dynamics(b);  // DYNAMICS before BODY_STATE (supervisor_dynamics.cpp)
  publish(lcm_, "BODY_STATE", b);
}

std::string SupervisorNode::waiting_for() const {
  std::string s;
  for (int leg = 1; leg <= kNumLegs; ++leg)
    if (!det_.leg(leg).in && det_.awaited(leg) && !replies_in_) s += (s.empty() ? "" : ", ") + leg_state_channel(leg);
  for (const auto& n : opt_.ack_nodes)
    if (!acks_in_.count(n)) s += (s.empty() ? "" : ", ") + std::string("TICK_ACK from ") + n;
  return s;
}

}  // namespace asv
