#include "asv/legbus/actuator_board.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace asv::legbus {

namespace {
double toward(double at, double target, double max_step) {
  const double d = target - at;
  if (std::abs(d) <= max_step) return target;
  return at + std::copysign(max_step, d);
}
}  // namespace

JointValues servo_step(const JointValues& at, const JointValues& target, const ServoModel& servo, double dt) {
  return {toward(at.d1, target.d1, servo.max_rate_d1 * dt), toward(at.d2, target.d2, servo.max_rate_d2 * dt),
          toward(at.theta, target.theta, servo.max_rate_theta * dt)};
}

ActuatorBoard::ActuatorBoard(const ActuatorBoardConfig& config, const JointValues& initial)
    : cfg_(config), at_(initial), setpoint_rx_(setpoint_id(valid_leg(config.leg) ? config.leg : 1)) {
  if (!valid_leg(cfg_.leg)) throw std::invalid_argument("actuator board: leg must be 1..6");
  if (!(cfg_.tick > 0.0)) throw std::invalid_argument("actuator board: tick must be > 0 s");
  if (cfg_.watchdog_syncs < 1) throw std::invalid_argument("actuator board: watchdog_syncs must be >= 1");
}

void ActuatorBoard::send_heartbeat(std::vector<CanFrame>& out) {
  out.push_back(make_heartbeat(actuator_node(cfg_.leg), state_));
}

void ActuatorBoard::advance(int64_t now_us, std::vector<CanFrame>& out) {
  if (!booted_) {  // power-up: the boot-up message, then pre-operational (CiA 301)
    booted_ = true;
    state_ = NmtState::kBootUp;
    send_heartbeat(out);
    state_ = NmtState::kPreOperational;
    next_heartbeat_us_ = now_us + std::llround(cfg_.heartbeat_period * 1e6);
    return;
  }
  const int64_t period = std::max<int64_t>(1, std::llround(cfg_.heartbeat_period * 1e6));
  if (now_us >= next_heartbeat_us_) {
    send_heartbeat(out);
    // one heartbeat however long the gap (a producer does not catch up)
    next_heartbeat_us_ += period * ((now_us - next_heartbeat_us_) / period + 1);
  }
}

void ActuatorBoard::send_emcy(uint16_t code, uint8_t reg, std::vector<CanFrame>& out) {
  Emcy e;
  e.node = actuator_node(cfg_.leg);
  e.error_code = code;
  e.error_register = reg;
  // manufacturer bytes: which joints are frozen (bit 0..2) and the missed SYNCs
  e.manufacturer[0] = static_cast<uint8_t>((frozen_[0] ? 1 : 0) | (frozen_[1] ? 2 : 0) | (frozen_[2] ? 4 : 0));
  e.manufacturer[1] = static_cast<uint8_t>(std::min(missed_, 255));
  out.push_back(make_emcy(e));
  ++counters_.emcy_sent;
}

void ActuatorBoard::on_nmt(const Nmt& n, std::vector<CanFrame>& out) {
  if (!n.addresses(actuator_node(cfg_.leg))) return;
  ++counters_.nmt_commands;
  const NmtState next = nmt_next_state(state_, n.command);
  if (n.command == NmtCommand::kResetNode || n.command == NmtCommand::kResetCommunication) {
    // a reset: the communication state starts again (a fresh E2E reference, no latched setpoint), the
    // boot-up message, then pre-operational; the joints stay where they are (hydraulic lock)
    setpoint_rx_.reset();
    pending_.reset();
    latched_.reset();
    missed_ = 0;
    holding_ = watchdog_ = false;
    state_ = NmtState::kBootUp;
    send_heartbeat(out);
    state_ = NmtState::kPreOperational;
    return;
  }
  state_ = next;
  if (state_ != NmtState::kOperational) pending_.reset();
}

void ActuatorBoard::on_sync(std::vector<CanFrame>& out) {
  ++counters_.syncs;
  if (pending_) {
    latched_ = pending_->value;
    feedback_counter_ = pending_->counter;  // feedback k carries the tag of setpoint k
    pending_.reset();
    ++counters_.latched;
    missed_ = 0;
    if (watchdog_) {  // a valid setpoint again: the lock opens, the error is cleared
      watchdog_ = false;
      send_emcy(emcy::kNoError, 0, out);
    }
  } else {
    ++counters_.missed_setpoints;
    feedback_counter_ = static_cast<uint8_t>((feedback_counter_ + 1) % e2e::kCounterModulo);
    if (++missed_ >= cfg_.watchdog_syncs && !watchdog_) {
      watchdog_ = true;
      ++counters_.watchdog_trips;
      // the controller fell silent: its next setpoint (a restarted controller counts from anywhere) is taken as
      // the receiver's new reference, as after a reset
      setpoint_rx_.reset();
      send_emcy(emcy::kRpdoTimeout, emcy::kRegGeneric | emcy::kRegCommunication, out);
    }
  }
  // the hydraulic lock: the watchdog, or nothing latched yet. The setpoint's hold bit (the controller's
  // containment) is not a lock: a held leg still places a foot in the air straight down.
  holding_ = watchdog_ || !latched_;
  // the servo follows the latched setpoint (the last one until the watchdog trips); frozen joints stay
  if (!holding_) {
    JointValues target{latched_->d1, latched_->d2, latched_->theta};
    if (frozen_[0]) target.d1 = at_.d1;
    if (frozen_[1]) target.d2 = at_.d2;
    if (frozen_[2]) target.theta = at_.theta;
    at_ = servo_step(at_, target, cfg_.servo, cfg_.tick);
  }
  Feedback fb;
  fb.d1 = at_.d1, fb.d2 = at_.d2, fb.theta = at_.theta;
  fb.holding = holding_;
  fb.watchdog = watchdog_;
  fb.fault = frozen_[0] || frozen_[1] || frozen_[2];
  CanFrame f;
  encode_feedback(cfg_.leg, fb, feedback_counter_, f, counters_.clamps);
  out.push_back(f);
  ++counters_.feedback_sent;
  const int load_every = std::max(1, static_cast<int>(std::lround(cfg_.load_period / cfg_.tick)));
  if (++syncs_since_load_ >= load_every) {
    syncs_since_load_ = 0;
    Load l = load_;
    l.counter = feedback_counter_;
    CanFrame lf;
    encode_load(cfg_.leg, l, lf, counters_.clamps);
    out.push_back(lf);
  }
}

void ActuatorBoard::on_frame(const CanFrame& f, std::vector<CanFrame>& out) {
  const FrameInfo info = classify(f);
  switch (info.kind) {
    case FrameKind::kNmt: {
      const auto n = parse_nmt(f);
      if (!n.ok()) {
        ++counters_.rejected_other;
        return;
      }
      on_nmt(n.value, out);
      return;
    }
    case FrameKind::kSync: {
      if (!parse_sync(f).ok()) {
        ++counters_.rejected_other;
        return;
      }
      if (state_ == NmtState::kOperational) on_sync(out);
      return;
    }
    case FrameKind::kSetpoint: {
      if (info.leg != cfg_.leg) return;
      // checked in every state (the counters see every frame), used only while operational
      const e2e::Status s = setpoint_rx_.check(f);
      if (!e2e::accepted(s)) return;
      const auto d = decode_setpoint(f);
      if (!d.ok()) return;  // the E2E check passed, so only a broken codec could get here
      if (state_ == NmtState::kOperational) pending_ = d.value;
      return;
    }
    default:
      return;  // another node's traffic
  }
}

void ActuatorBoard::freeze_joint(int joint, bool frozen) {
  if (joint >= 0 && joint < 3) frozen_[joint] = frozen;
}

}  // namespace asv::legbus
