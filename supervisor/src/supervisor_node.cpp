#include "asv/supervisor_node.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "asv/event_t.hpp"
#include "asv/heartbeat_t.hpp"
#include "asv/leg_command_t.hpp"
#include "asv/messages.hpp"
#include "asv/process.hpp"

namespace asv {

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
  return so;
}

SupervisorNode::SupervisorNode(lcm::LCM& lcm, SupervisorOptions options, Clock clock)
    : lcm_(lcm), opt_(std::move(options)), clock_(std::move(clock)), subs_(lcm, counters_),
      sup_(opt_.walk, opt_.gait) {
  active_.input.kind = DriverInput::Kind::Stop;
  active_.input.gait = opt_.gait;
  for (int leg = 1; leg <= kNumLegs; ++leg)
    subs_.on<leg_state_t>(leg_state_channel(leg), [this](const leg_state_t& m, const std::string&) { on_leg_state(m); });
  subs_.on<tick_ack_t>("TICK_ACK", [this](const tick_ack_t& m, const std::string&) { on_ack(m); });
  subs_.on<driver_command_t>("DRIVER_COMMAND",
                             [this](const driver_command_t& m, const std::string&) { on_driver_command(m); });
  if (!opt_.wait_for.empty())
    subs_.on<heartbeat_t>("HEARTBEAT", [this](const heartbeat_t& h, const std::string&) { heard_.insert(get_text(h.name)); });
  period_us_ = std::max<int64_t>(1, std::llround(opt_.walk.dt * 1e6));
}

void SupervisorNode::event(int8_t severity, int16_t kind, int8_t leg, const std::string& text) {
  publish(lcm_, "EVENT", make_event(severity, kind, leg, opt_.name, sup_.tick(), sup_.tick() * opt_.walk.dt, text, clock_()));
}

namespace {
bool same_input(const DriverInput& a, const DriverInput& b) {
  return a.kind == b.kind && a.gait == b.gait && a.vx == b.vx && a.vy == b.vy && a.wz == b.wz && a.speed == b.speed &&
         a.heading == b.heading;
}
}  // namespace

bool SupervisorNode::accept(const DriverInput& in, int8_t source, int64_t seq, const std::string& who) {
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
  last_ = sup_.step(in);
  if (active_.input.kind == DriverInput::Kind::Reset) active_.input.kind = DriverInput::Kind::Stop;
  leg_in_.fill(false);
  acks_in_.clear();
  replies_in_ = false;
  tick_started_us_ = monotonic_us();
  publish(lcm_, "LEG_COMMAND", make_leg_command(last_, sup_, clock_()));
}

void SupervisorNode::on_leg_state(const leg_state_t& m) {
  std::string why;
  const auto st = foot_state_from(m, &why);
  if (!st || m.tick > sup_.tick()) {
    ++counters_.rejected;
    return;
  }
  if (m.tick != sup_.tick()) {
    // late (realtime): newer than what we have, so it replaces the last good one; else stale
    if (opt_.realtime && m.tick > sup_.leg(m.leg).tick) sup_.update_leg(m.leg, *st, m.tick);
    return;
  }
  if (leg_in_[m.leg - 1]) return;  // duplicate
  sup_.update_leg(m.leg, *st, m.tick);
  leg_in_[m.leg - 1] = true;
  leg_warnings_[m.leg - 1] = m.warnings;
  check_complete();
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
  for (bool b : leg_in_)
    if (!b) return;
  if (!replies_in_) {
    // the sixth reply: its latency from LEG_COMMAND; realtime ends the tick at its boundary
    latency_us_.push_back(static_cast<int32_t>(std::min<int64_t>(monotonic_us() - tick_started_us_, INT32_MAX)));
    replies_in_ = true;
    if (opt_.realtime) return;
    publish_body_state();
  }
  if (opt_.realtime) return;
  if (acks_in_.size() < opt_.ack_nodes.size()) return;
  completed_ = sup_.tick();
  if (opt_.run_ticks > 0 && completed_ >= opt_.run_ticks) {
    finish();
    return;
  }
  run_tick();
}

void SupervisorNode::finish() {
  if (finished_) return;
  finished_ = true;
  event(event_t::SEV_INFO, event_t::KIND_RUN_FINISHED, 0, "run finished after " + std::to_string(completed_) + " ticks");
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
      fail("no heartbeat within " + std::to_string(opt_.start_timeout_us / 1000000.0).substr(0, 4) + " s from: " + missing);
    }
    return;
  }
  if (opt_.realtime) {
    if (now >= next_boundary_us_) realtime_boundary(now);
  } else if (opt_.reply_timeout_us > 0 && now - tick_started_us_ > opt_.reply_timeout_us) {
    fail("tick " + std::to_string(sup_.tick()) + ": no reply within " + std::to_string(opt_.reply_timeout_us / 1000) +
         " ms from: " + waiting_for());
  }
}

int64_t SupervisorNode::wakeup() const {
  if (!started_ || finished_) return 0;
  if (opt_.realtime) return next_boundary_us_;
  return opt_.reply_timeout_us > 0 ? tick_started_us_ + opt_.reply_timeout_us + 1 : 0;
}

void SupervisorNode::realtime_boundary(int64_t now) {
  int late = 0;
  for (int i = 0; i < kNumLegs; ++i)
    if (!leg_in_[i]) ++late;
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
  std::vector<int32_t> v = latency_us_;
  std::sort(v.begin(), v.end());
  auto q = [&](double p) { return v.empty() ? 0 : v[std::min(v.size() - 1, static_cast<std::size_t>(p * v.size()))]; };
  j["reply_latency_us"] = {{"samples", v.size()}, {"p50", q(0.5)}, {"p99", q(0.99)}, {"max", v.empty() ? 0 : v.back()}};
  j["commands_clamped"] = clamped_;
  j["commands_rejected"] = rejected_;
  j["failure"] = failure_;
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
  b.stability_margin = sup_.stability_margin();
  b.supporting_legs = static_cast<int8_t>(sup_.supporting_mask());
  b.faulty_legs = 0;
  b.late_leg_states = late_leg_states_;
  b.clamped_commands = clamped_;
  b.rejected_commands = rejected_;
  int32_t w = 0;
  if (tk.warn_cwv) w |= body_state_t::WARN_OUTSIDE_CWV;
  if (tk.warn_decel) w |= body_state_t::WARN_DECELERATION;
  if (active_.clamped) w |= body_state_t::WARN_CLAMPED;
  if (opt_.realtime && !std::all_of(leg_in_.begin(), leg_in_.end(), [](bool b) { return b; })) w |= body_state_t::WARN_LEG_LATE;
  if (b.stability_margin <= 0.0) w |= body_state_t::WARN_UNSTABLE;
  for (int32_t lw : leg_warnings_) {
    if (lw & leg_state_t::WARN_JOINT_LIMIT) w |= body_state_t::WARN_JOINT_LIMIT;
    if (lw & leg_state_t::WARN_IK_DOMAIN) w |= body_state_t::WARN_IK_DOMAIN;
  }
  b.warnings = w;
  const bool moving = tk.rates.trans.head<2>().norm() > 1e-4 || std::abs(tk.rates.rot.z()) > 1e-4;
  const bool ordered_motion = in.kind == DriverInput::Kind::Motion &&
                              (in.vx != 0.0 || in.vy != 0.0 || in.wz != 0.0 || in.speed != 0.0);
  b.mode = (moving || ordered_motion) ? body_state_t::MODE_WALKING : body_state_t::MODE_STANDING;
  publish(lcm_, "BODY_STATE", b);
}

std::string SupervisorNode::waiting_for() const {
  std::string s;
  for (int i = 0; i < kNumLegs; ++i)
    if (!leg_in_[i]) s += (s.empty() ? "" : ", ") + leg_state_channel(i + 1);
  for (const auto& n : opt_.ack_nodes)
    if (!acks_in_.count(n)) s += (s.empty() ? "" : ", ") + std::string("TICK_ACK from ") + n;
  return s;
}

}  // namespace asv
