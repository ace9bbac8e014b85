#include "asv/legbus/leg_bus_port.hpp"

#include <cmath>
#include <stdexcept>

namespace asv::legbus {

const char* port_fault_name(PortFault f) {
  switch (f) {
    case PortFault::kNone:
      return "none";
    case PortFault::kMissing:
      return "feedback missing";
    case PortFault::kRejected:
      return "feedback rejected";
    case PortFault::kTracking:
      return "tracking beyond tolerance";
    case PortFault::kReported:
      return "actuator reports a fault";
    case PortFault::kNotStarted:
      return "actuator node not operational";
    case PortFault::kStale:
      return "feedback counter stale";
  }
  return "?";
}

int reject_ticks_for(double tick_rate_hz, double fraction, double false_faults_per_hour) {
  if (!(tick_rate_hz > 0.0) || !std::isfinite(tick_rate_hz))
    throw std::invalid_argument("reject_ticks_for: the tick rate must be > 0 Hz");
  if (!(fraction > 0.0 && fraction < 1.0)) throw std::invalid_argument("reject_ticks_for: the fraction is in (0, 1)");
  const double ticks_per_hour = tick_rate_hz * 3600.0;
  int n = 1;
  while (std::pow(fraction, n) * ticks_per_hour >= false_faults_per_hour) ++n;
  return n;
}

LegBusPort::LegBusPort(const LegBusPortConfig& config)
    : cfg_(config), feedback_rx_(feedback_id(valid_leg(config.leg) ? config.leg : 1)) {
  if (!valid_leg(cfg_.leg)) throw std::invalid_argument("leg bus port: leg must be 1..6");
  if (cfg_.fault_ticks < 1 || cfg_.reject_ticks < 1)
    throw std::invalid_argument("leg bus port: fault_ticks and reject_ticks must be >= 1");
}

CanFrame LegBusPort::setpoint(int64_t tick, const JointValues& q, bool hold, bool support) {
  tick_ = tick;
  tag_ = e2e::tick_tag(tick);
  feedback_.reset();
  rejected_this_tick_ = corrupt_this_tick_ = repeated_this_tick_ = false;
  Setpoint sp;
  sp.d1 = q.d1, sp.d2 = q.d2, sp.theta = q.theta;
  sp.hold = hold;
  sp.support = support;
  CanFrame f;
  encode_setpoint(cfg_.leg, sp, tag_, f, counters_.clamps);
  // what the actuator will see: the frame's values (clamped, quantised)
  const auto back = decode_setpoint(f);
  sent_ = back.ok() ? JointValues{back.value.value.d1, back.value.value.d2, back.value.value.theta} : q;
  ++counters_.setpoints_sent;
  return f;
}

void LegBusPort::on_frame(const CanFrame& f) {
  const FrameInfo info = classify(f);
  if (info.leg != cfg_.leg || info.node != actuator_node(cfg_.leg)) {
    if (info.kind == FrameKind::kNmt) {  // an ESTOP by anyone stops our node too; a start by anyone releases it
      const auto n = parse_nmt(f);
      if (n.ok() && n.value.addresses(actuator_node(cfg_.leg))) {
        if (n.value.command == NmtCommand::kStop) estop_seen_ = true;
        if (n.value.command == NmtCommand::kStart) estop_seen_ = false;
      }
    }
    return;
  }
  ++counters_.frames_received;
  switch (info.kind) {
    case FrameKind::kFeedback: {
      const e2e::Status s = feedback_rx_.check(f);
      if (!e2e::accepted(s)) {
        rejected_this_tick_ = true;
        if (s == e2e::Status::kRepeated) repeated_this_tick_ = true;
        if (s == e2e::Status::kBadCrc || s == e2e::Status::kWrongDlc) corrupt_this_tick_ = true;
        return;
      }
      const auto d = decode_feedback(f);
      if (!d.ok()) return;
      newest_ = d.value.value;
      if (d.value.counter == tag_) feedback_ = d.value;
      armed_ = true;
      return;
    }
    case FrameKind::kHeartbeat: {
      const auto h = parse_heartbeat(f);
      if (!h.ok()) {
        ++counters_.malformed;
        return;
      }
      node_state_ = h.value.state;
      if (h.value.state == NmtState::kBootUp || h.value.state == NmtState::kPreOperational) {
        if (!estop_seen_) start_pending_ = true;
        if (h.value.state == NmtState::kBootUp) feedback_rx_.reset();  // a fresh counter reference after a reset
      }
      if (h.value.state == NmtState::kStopped && !start_pending_) estop_seen_ = true;
      if (h.value.state == NmtState::kOperational) estop_seen_ = false;  // started again (by the operator's release)
      return;
    }
    case FrameKind::kEmcy: {
      const auto e = parse_emcy(f);
      if (!e.ok()) {
        ++counters_.malformed;
        return;
      }
      ++counters_.emcy;
      if (emcy_history_.size() >= 16) emcy_history_.erase(emcy_history_.begin());
      emcy_history_.push_back(e.value);
      return;
    }
    case FrameKind::kLoad: {
      const auto l = decode_load(f);
      if (!l.ok()) {
        ++counters_.malformed;
        return;
      }
      load_ = l.value.value;
      ++counters_.load_frames;
      return;
    }
    default:
      return;
  }
}

bool LegBusPort::has_feedback(int64_t tick) const { return tick == tick_ && feedback_.has_value(); }

PortTick LegBusPort::end_tick(int64_t tick, const JointValues& commanded) {
  PortTick r;
  r.tick = tick;
  r.sent = sent_;
  r.load = load_;
  const bool valid = tick == tick_ && feedback_.has_value();
  r.feedback_valid = valid;
  const std::optional<Feedback> fb = valid ? std::optional<Feedback>(feedback_->value) : newest_;
  if (fb) {
    r.measured = {fb->d1, fb->d2, fb->theta};
    r.holding = fb->holding, r.watchdog = fb->watchdog, r.reported_fault = fb->fault;
  } else {
    r.measured = commanded;
  }
  r.tracking_error = {r.measured.d1 - commanded.d1, r.measured.d2 - commanded.d2, r.measured.theta - commanded.theta};
  if (!valid) ++counters_.missing_feedback;

  // this tick's verdict
  rejected_ticks_ = !valid && corrupt_this_tick_ && !repeated_this_tick_ ? rejected_ticks_ + 1 : 0;
  if (valid) {
    const JointValues& m = r.measured;
    if (r.reported_fault || r.watchdog)
      r.bad = PortFault::kReported;
    else if (std::abs(m.d1 - sent_.d1) > cfg_.tolerance_d1 || std::abs(m.d2 - sent_.d2) > cfg_.tolerance_d2 ||
             std::abs(m.theta - sent_.theta) > cfg_.tolerance_theta)
      r.bad = PortFault::kTracking;
  } else if (!armed_) {
    r.bad = ++ticks_unarmed_ > cfg_.startup_ticks ? PortFault::kNotStarted : PortFault::kNone;
  } else if (repeated_this_tick_) {
    r.bad = PortFault::kStale;  // the node's counter did not move: no new feedback
  } else if (corrupt_this_tick_) {
    r.bad = rejected_ticks_ >= cfg_.reject_ticks ? PortFault::kRejected : PortFault::kNone;
  } else if (rejected_this_tick_) {
    r.bad = PortFault::kNone;  // resynchronising after lost frames: counted by the E2E check, not a fault
  } else {
    r.bad = PortFault::kMissing;
  }
  if (r.bad == PortFault::kNone) {
    bad_ticks_ = 0;
    if (valid && fault_) {  // one good tick ends the fault
      fault_ = false;
      cause_ = PortFault::kNone;
    }
  } else {
    ++bad_ticks_;
    const bool now = r.bad == PortFault::kRejected || r.bad == PortFault::kNotStarted || bad_ticks_ >= cfg_.fault_ticks;
    if (now && !fault_) {
      fault_ = true;
      cause_ = r.bad;
      ++counters_.faults;
      if (!estop_seen_) {  // bring the node back: reset, then start on its boot-up
        reset_pending_ = true;
        ticks_since_reset_ = 0;
      }
    }
  }
  if (fault_ && !valid && !estop_seen_ && ++ticks_since_reset_ >= cfg_.nmt_retry_ticks) {
    reset_pending_ = true;
    ticks_since_reset_ = 0;
  }
  r.actuator_fault = fault_;
  r.fault_cause = cause_;
  r.bad_ticks = bad_ticks_;
  return r;
}

std::optional<CanFrame> LegBusPort::nmt_request() {
  const uint8_t node = actuator_node(cfg_.leg);
  if (reset_pending_) {
    reset_pending_ = false;
    start_pending_ = false;
    feedback_rx_.reset();
    armed_ = false;
    ticks_unarmed_ = 0;
    ++counters_.nmt_sent;
    return make_nmt(NmtCommand::kResetNode, node);
  }
  if (start_pending_) {  // a new session with the node: the first feedback is the counter's new reference
    start_pending_ = false;
    feedback_rx_.reset();
    ++counters_.nmt_sent;
    return make_nmt(NmtCommand::kStart, node);
  }
  return std::nullopt;
}

void LegBusPort::advance(int64_t now_us, std::vector<CanFrame>& out) {
  const int64_t period = std::max<int64_t>(1, std::llround(cfg_.heartbeat_period * 1e6));
  if (next_heartbeat_us_ < 0 || now_us >= next_heartbeat_us_) {
    out.push_back(make_heartbeat(leg_controller_node(cfg_.leg), NmtState::kOperational));
    next_heartbeat_us_ = (next_heartbeat_us_ < 0 ? now_us : next_heartbeat_us_) +
                         period * (next_heartbeat_us_ < 0 ? 1 : (now_us - next_heartbeat_us_) / period + 1);
  }
}

}  // namespace asv::legbus
