#include "asv/leg_node.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "asv/event_t.hpp"
#include "asv/heartbeat_t.hpp"
#include "asv/messages.hpp"
#include "asv/process.hpp"

namespace asv {

LegNode::LegNode(TransportRef transport, int leg, LegNodeOptions options, Clock clock, Clock mono, Log log)
    : lcm_(std::move(transport)),
      opt_(std::move(options)),
      clock_(std::move(clock)),
      mono_(mono ? std::move(mono) : Clock(monotonic_us)),
      log_(std::move(log)),
      subs_(lcm_, counters_),
      ctl_(leg),
      channel_(leg_state_channel(leg)) {
  if (opt_.name.empty()) opt_.name = "leg" + std::to_string(leg);
  if (opt_.terrain && opt_.swing != SwingProfile::Listing)
    throw std::invalid_argument(opt_.name +
                                ": the smooth swing is for level ground; with a terrain the foot touches "
                                "down by contact on the listing's path (docs/dynamics.md \"A smooth swing\")");
  subs_.on<leg_command_t>("LEG_COMMAND", [this](const leg_command_t& m, const std::string&) { on_command(m); });
  if (opt_.command_key)  // authenticated commands (command_auth.hpp): FAULT_INJECT signed only
    auth_ = std::make_unique<CommandGate>(
        opt_.command_key, counters_,
        [this](const std::string& text) { event(event_t::SEV_WARNING, event_t::KIND_COMMAND_REJECTED, text); }, clock_);
  subscribe_command<fault_inject_t>(
      subs_, auth_.get(), "FAULT_INJECT", [this](const fault_inject_t& m) { on_fault_inject(m); },
      [this](const fault_inject_t& m) { return m.leg == this->leg(); });
  if (opt_.terrain) subscribe_terrain();  // docs/terrain.md (leg_terrain.cpp)
}

void LegNode::event(int8_t severity, int16_t kind, const std::string& text) {
  publish(lcm_, "EVENT",
          make_event(severity, kind, static_cast<int8_t>(leg()), opt_.name, last_tick_, last_t_, text, clock_()));
  if (log_) log_(text);
}

int8_t LegNode::mode_of(const LegTickResult& r, bool hold) const {
  if (!hold) return leg_state_t::MODE_WALKING;
  return r.state.sub == SubPhase::Support ? leg_state_t::MODE_READY : leg_state_t::MODE_HOLDING;
}

int8_t LegNode::heartbeat_state() const {
  if (self_hold_ || (last_cmd_ && last_cmd_->hold)) return heartbeat_t::STATE_HOLDING;
  return heartbeat_t::STATE_RUNNING;
}

void LegNode::on_command(const leg_command_t& m) {
  if (paused_) return;
  if (!admit_command(m)) return;  // hostile input (leg_input.cpp)
  // a command for a tick already done (duplicate, or late) is ignored; a reset restarts the count
  if (m.tick <= last_tick_ && !m.reset && ctl_.has_state()) return;
  // the backlog of a stopped process: skipped (the gap below rebuilds the state from the echo)
  if (opt_.stale_us > 0 && m.utime > 0 && clock_() - m.utime > opt_.stale_us && ctl_.has_state()) {
    counters_.reject(input_rejections_t::REASON_STALE);
    return;
  }
  std::string why;
  auto cmd = leg_tick_command(m, ctl_.leg(), thesis::kDeltaTime, &why);
  if (!cmd) {
    counters_.reject(why.find("finite") != std::string::npos || why.find("NaN") != std::string::npos
                         ? input_rejections_t::REASON_NON_FINITE
                         : input_rejections_t::REASON_OUT_OF_RANGE);
    return;
  }
  // commands were missed (a freeze, lost datagrams, a hold on silence): the supervisor's copy of
  // this leg, which also follows a locked leg with the body, is where the leg really is
  if (ctl_.has_state() && !m.reset && (m.tick > last_tick_ + 1 || self_hold_)) ctl_.forget();
  cmd->swing = opt_.swing;
  if (opt_.terrain) add_terrain_input(*cmd);  // the map and the last tick's contact (leg_terrain.cpp)
  if (self_hold_) {
    self_hold_ = false;
    event(event_t::SEV_INFO, event_t::KIND_LEG_HOLDING,
          "LEG_COMMAND again at tick " + std::to_string(m.tick) + ": hold ended");
  }
  const LegTickResult r = ctl_.step(*cmd);
  last_tick_ = m.tick;
  last_cmd_utime_ = m.utime;
  last_t_ = m.t;
  last_cmd_ = *cmd;
  last_cmd_us_ = mono_();
  if (opt_.terrain) publish_terrain(r, m.tick, m.t, cmd->gait), track_touchdown_fault(*cmd, r);  // leg_terrain.cpp
  leg_state_t st = make_leg_state(ctl_.leg(), r, m.tick, m.t, mode_of(r, cmd->hold), clock_());
  if (touchdown_fault_) st.mode = leg_state_t::MODE_FAULTY;
  if (bus_) {
    bus_send(st, r.joints, cmd->hold);
    return;
  }
  emit(st);
}

void LegNode::on_fault_inject(const fault_inject_t& m) {
  if (paused_ || m.leg != leg()) return;
  if (!admit_fault_inject(m)) return;  // hostile input (leg_input.cpp)
  inject(m);
}

void LegNode::inject(const fault_inject_t& m) {
  switch (m.kind) {
    case fault_inject_t::KIND_CLEAR:
      delay_s_ = 0.0, drop_fraction_ = 0.0, garble_ = false;
      break;
    case fault_inject_t::KIND_DELAY:
      if (std::isfinite(m.delay_s) && m.delay_s >= 0.0 && m.delay_s <= 10.0)
        delay_s_ = m.delay_s;
      else
        counters_.reject(input_rejections_t::REASON_OUT_OF_RANGE);
      break;
    case fault_inject_t::KIND_DROP:
      if (std::isfinite(m.fraction) && m.fraction >= 0.0 && m.fraction <= 1.0) {
        drop_fraction_ = m.fraction;
        rng_.seed(static_cast<uint64_t>(m.seed));
      } else {
        counters_.reject(input_rejections_t::REASON_OUT_OF_RANGE);
      }
      break;
    case fault_inject_t::KIND_GARBLE:
      garble_ = true;
      break;
    default:
      counters_.reject(input_rejections_t::REASON_OUT_OF_RANGE);
      return;
  }
  if (log_) {
    const char* names[] = {"clear", "delay", "drop", "garble"};
    log_(std::string("fault injection: ") + names[m.kind] +
         (m.kind == fault_inject_t::KIND_DELAY ? " " + std::to_string(m.delay_s) + " s" : "") +
         (m.kind == fault_inject_t::KIND_DROP ? " " + std::to_string(m.fraction) : ""));
  }
}

void LegNode::emit(leg_state_t m) {
  if (delay_s_ > 0.0 || drop_fraction_ > 0.0 || garble_) m.warnings |= leg_state_t::WARN_FAULT_INJECTED;
  if (drop_fraction_ > 0.0) {
    const double u = static_cast<double>(rng_() >> 11) * 0x1.0p-53;  // portable uniform [0, 1)
    if (u < drop_fraction_) {
      ++dropped_;
      return;
    }
  }
  if (garble_) {
    const double nan = std::nan("");
    for (int i = 0; i < 3; ++i) m.foot_earth[i] = m.foot_body[i] = nan;
    m.d1 = nan;
  }
  if (delay_s_ > 0.0 || !delayed_.empty()) {  // keep the order of states behind a delay
    delayed_.emplace_back(mono_() + std::llround(delay_s_ * 1e6), m);
    return;
  }
  send(m);
}

void LegNode::send(const leg_state_t& m) { publish(lcm_, channel_, m); }

void LegNode::poll(int64_t now) {
  if (paused_) return;
  while (!delayed_.empty() && delayed_.front().first <= now) {
    send(delayed_.front().second);
    delayed_.pop_front();
  }
  if (!last_cmd_ || !ctl_.has_state()) return;
  const int64_t dt_us = std::max<int64_t>(1, std::llround(last_cmd_->dt * 1e6));
  const int64_t limit = std::max<int64_t>(opt_.miss_limit * dt_us, opt_.hold_timeout_us);
  if (!self_hold_ && now - last_cmd_us_ > limit) {
    self_hold_ = true;
    next_hold_us_ = now;
    event(event_t::SEV_WARNING, event_t::KIND_LEG_HOLDING,
          "holding: no LEG_COMMAND for " + std::to_string((now - last_cmd_us_) / 1000) + " ms");
  }
  while (self_hold_ && now >= next_hold_us_) {
    // one held tick with the last body pose: a supporting foot stays, a foot in the air goes down
    LegTickCommand c = *last_cmd_;
    c.hold = true;
    c.reset = false;
    const LegTickResult r = ctl_.step(c);
    leg_state_t st = make_leg_state(ctl_.leg(), r, last_tick_, last_t_, leg_state_t::MODE_HOLDING, clock_());
    emit(st);
    next_hold_us_ += dt_us;
    if (next_hold_us_ <= now) next_hold_us_ = now + dt_us;
  }
}

int64_t LegNode::wakeup() const {
  int64_t w = 0;
  auto at = [&](int64_t t) { w = w == 0 ? t : std::min(w, t); };
  if (!delayed_.empty()) at(delayed_.front().first);
  if (self_hold_)
    at(next_hold_us_);
  else if (last_cmd_) {
    const int64_t dt_us = std::max<int64_t>(1, std::llround(last_cmd_->dt * 1e6));
    at(last_cmd_us_ + std::max<int64_t>(opt_.miss_limit * dt_us, opt_.hold_timeout_us) + 1);
  }
  return w;
}

// ------------------------------------------------------------------------------ the leg bus

void LegNode::attach_bus(legbus::Bus* bus, const legbus::LegBusPortConfig& config) {
  bus_ = bus;
  legbus::LegBusPortConfig c = config;
  c.leg = leg();
  port_.emplace(c);
  actuators_channel_ = "LEG_ACTUATORS_" + std::to_string(leg());
}

void LegNode::bus_flush_nmt() {
  if (auto n = port_->nmt_request()) bus_->send(*n);
}

void LegNode::bus_advance(int64_t now_us) {
  if (!bus_ || paused_) return;
  bus_out_.clear();
  port_->advance(now_us, bus_out_);
  for (const auto& f : bus_out_) bus_->send(f);
}

void LegNode::bus_send(const leg_state_t& st, const JointValues& q, bool hold) {
  if (pending_) bus_finish();  // a new tick while the last one still waits: that feedback is missing
  bus_flush_nmt();             // the node's start (or reset) goes before the setpoint
  const bool support = st.sub_phase == static_cast<int8_t>(SubPhase::Support);
  bus_->send(port_->setpoint(st.tick, q, hold, support));
  if (opt_.bus_latency) setpoint_us_ = clock_(), feedback_us_ = -1;
  pending_ = st;
  pending_joints_ = q;
  service_bus();
}

void LegNode::service_bus() {
  if (!bus_ || paused_) return;
  arrived_.clear();
  bus_->receive(arrived_);
  for (const auto& d : arrived_) port_->on_frame(d.frame);
  if (pending_ && port_->has_feedback(pending_->tick)) {
    if (opt_.bus_latency) feedback_us_ = clock_();
    bus_finish();
  }
}

void LegNode::bus_deadline() {
  if (!bus_ || paused_) return;
  service_bus();
  if (pending_) bus_finish();
}

void LegNode::bus_finish() {
  leg_state_t st = *pending_;
  pending_.reset();
  const legbus::PortTick pt = port_->end_tick(st.tick, pending_joints_);
  if (pt.actuator_fault) st.mode = leg_state_t::MODE_FAULTY;
  if (pt.actuator_fault != actuator_fault_) {
    actuator_fault_ = pt.actuator_fault;
    event(pt.actuator_fault ? event_t::SEV_ERROR : event_t::SEV_INFO, event_t::KIND_ACTUATOR_FAULT,
          pt.actuator_fault ? std::string("actuator fault: ") + legbus::port_fault_name(pt.fault_cause)
                            : std::string("actuators answer again: actuator fault cleared"));
  }
  // LEG_ACTUATORS_n k goes out before LEG_STATE_n k, so that whoever has the tick's leg state has its actuators too
  // (the recorder's trace bus group, docs/trace_format.md)
  leg_actuators_t a{};
  a.utime = clock_();
  a.tick = st.tick;
  a.t = st.t;
  a.leg = static_cast<int8_t>(leg());
  const auto ns = port_->node_state();
  a.node_state = ns ? static_cast<int8_t>(*ns) : leg_actuators_t::NMT_UNKNOWN;
  a.setpoint[0] = pt.sent.d1, a.setpoint[1] = pt.sent.d2, a.setpoint[2] = pt.sent.theta;
  a.feedback_valid = pt.feedback_valid;
  a.measured[0] = pt.measured.d1, a.measured[1] = pt.measured.d2, a.measured[2] = pt.measured.theta;
  a.tracking_error[0] = pt.tracking_error.d1, a.tracking_error[1] = pt.tracking_error.d2;
  a.tracking_error[2] = pt.tracking_error.theta;
  a.status = static_cast<int8_t>((pt.holding ? leg_actuators_t::STATUS_HOLDING : 0) |
                                 (pt.watchdog ? leg_actuators_t::STATUS_WATCHDOG : 0) |
                                 (pt.reported_fault ? leg_actuators_t::STATUS_FAULT : 0));
  a.actuator_fault = pt.actuator_fault;
  a.bad_ticks = pt.bad_ticks;
  a.load[0] = pt.load.f_d1, a.load[1] = pt.load.f_d2, a.load[2] = pt.load.torque_theta;
  const auto& c = port_->counters();
  const auto& e = port_->feedback_checks();
  a.frames_sent = static_cast<int64_t>(c.setpoints_sent);
  a.frames_received = static_cast<int64_t>(c.frames_received);
  a.e2e_accepted = static_cast<int64_t>(e.accepted);
  a.e2e_lost = static_cast<int64_t>(e.lost);
  a.e2e_repeated = static_cast<int64_t>(e.repeated);
  a.e2e_wrong_sequence = static_cast<int64_t>(e.wrong_sequence + e.resync);
  a.e2e_bad_crc = static_cast<int64_t>(e.bad_crc);
  a.e2e_format = static_cast<int64_t>(e.wrong_dlc + e.wrong_id);
  a.clamped = static_cast<int64_t>(c.clamps.total());
  a.missing_feedback = static_cast<int64_t>(c.missing_feedback);
  a.emcy = static_cast<int64_t>(c.emcy);
  a.latency_us = opt_.bus_latency && pt.feedback_valid && feedback_us_ >= 0 ? feedback_us_ - setpoint_us_ : -1;
  publish(lcm_, actuators_channel_, a);
  emit(st);
  bus_flush_nmt();  // a fault asks for the node's reset at once
}

void LegNode::set_paused(bool p) {
  if (paused_ && !p) last_cmd_us_ = mono_();  // the thawed process's first look at the clock
  paused_ = p;
}

}  // namespace asv
