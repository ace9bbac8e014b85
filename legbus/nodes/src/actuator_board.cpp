#include "asv/legbus/actuator_board.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace asv::legbus {

namespace {
double toward(double at, double target, double max_step) {
  const double d = target - at;
  if (std::abs(d) <= max_step) return target;
  return at + std::copysign(max_step, d);
}
}  // namespace

const char* board_fault_name(BoardFault f) {
  switch (f) {
    case BoardFault::kSilence:
      return "silence";
    case BoardFault::kStuck:
      return "stuck";
    case BoardFault::kCorrupt:
      return "corrupt";
    case BoardFault::kStale:
      return "stale";
    case BoardFault::kBusOff:
      return "bus-off";
  }
  return "?";
}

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

void ActuatorBoard::emit(const CanFrame& f, std::vector<CanFrame>& out) {
  if (fault_active(BoardFault::kSilence) || fault_active(BoardFault::kBusOff)) {
    ++counters_.suppressed;
    return;
  }
  out.push_back(f);
}

void ActuatorBoard::send_heartbeat(std::vector<CanFrame>& out) {
  emit(make_heartbeat(actuator_node(cfg_.leg), state_), out);
}

bool ActuatorBoard::any_fault() const {
  for (const ActiveFault& a : faults_)
    if (a.active) return true;
  return false;
}

void ActuatorBoard::inject(const BoardFaultSpec& fault, std::vector<CanFrame>& out) {
  if (fault.kind == BoardFault::kStuck && (fault.joint < 0 || fault.joint > 2))
    throw std::invalid_argument("actuator board: a stuck joint is 0 (d1), 1 (d2) or 2 (theta), got " +
                                std::to_string(fault.joint));
  if (!(fault.fraction >= 0.0 && fault.fraction <= 1.0))
    throw std::invalid_argument("actuator board: the corrupt fraction is 0..1, got " + std::to_string(fault.fraction));
  if (!(fault.duration >= 0.0) || !std::isfinite(fault.duration))
    throw std::invalid_argument("actuator board: a fault's duration is >= 0 s (0: until cleared), got " +
                                std::to_string(fault.duration));
  if (fault.kind == BoardFault::kBusOff && !(fault.duration > 0.0))
    throw std::invalid_argument("actuator board: bus-off needs its rejoin time, a duration > 0 s");
  ActiveFault& a = faults_[static_cast<int>(fault.kind)];
  if (a.active) end_fault(fault.kind, out);  // the new one replaces it
  a.active = true;
  a.until_us = fault.duration > 0.0 ? now_us_ + std::llround(fault.duration * 1e6) : -1;
  switch (fault.kind) {
    case BoardFault::kStuck:
      stuck_joint_ = fault.joint;
      frozen_[fault.joint] = true;
      break;
    case BoardFault::kCorrupt:
      corrupt_fraction_ = fault.fraction;
      corrupt_rng_.seed(fault.seed);
      break;
    case BoardFault::kStale:
      stale_counter_ = feedback_counter_;  // the counter of the last feedback: it stops there
      break;
    case BoardFault::kBusOff:
      holding_ = true;  // the node knows it is off the bus: the joints stay locked where they are
      pending_.reset();
      break;
    case BoardFault::kSilence:
      break;
  }
}

void ActuatorBoard::end_fault(BoardFault f, std::vector<CanFrame>& out) {
  ActiveFault& a = faults_[static_cast<int>(f)];
  if (!a.active) return;
  a.active = false;
  a.until_us = -1;
  switch (f) {
    case BoardFault::kStuck:
      if (stuck_joint_ >= 0) frozen_[stuck_joint_] = false;
      stuck_joint_ = -1;
      break;
    case BoardFault::kCorrupt:
      corrupt_fraction_ = 0.0;
      break;
    case BoardFault::kBusOff:
      rejoin(out);
      break;
    case BoardFault::kSilence:
    case BoardFault::kStale:
      break;
  }
}

void ActuatorBoard::clear_faults(std::vector<CanFrame>& out) {
  for (int i = 0; i < kBoardFaultKinds; ++i) end_fault(static_cast<BoardFault>(i), out);
}

void ActuatorBoard::reset_communication() {
  setpoint_rx_.reset();
  pending_.reset();
  latched_.reset();
  missed_ = 0;
  holding_ = watchdog_ = false;
}

void ActuatorBoard::rejoin(std::vector<CanFrame>& out) {
  // back from bus-off (CiA 301: the node restarts its communication): a fresh communication state, the boot-up
  // message, pre-operational, and the EMCY that says where it was; the joints stayed locked
  ++counters_.bus_off_rejoins;
  reset_communication();
  state_ = NmtState::kBootUp;
  send_heartbeat(out);
  state_ = NmtState::kPreOperational;
  send_emcy(emcy::kRecoveredFromBusOff, emcy::kRegGeneric | emcy::kRegCommunication, out);
}

void ActuatorBoard::advance(int64_t now_us, std::vector<CanFrame>& out) {
  now_us_ = now_us;
  for (int i = 0; i < kBoardFaultKinds; ++i)
    if (faults_[i].active && faults_[i].until_us >= 0 && now_us >= faults_[i].until_us)
      end_fault(static_cast<BoardFault>(i), out);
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
  const std::size_t before = out.size();
  emit(make_emcy(e), out);
  if (out.size() > before) ++counters_.emcy_sent;
}

void ActuatorBoard::on_nmt(const Nmt& n, std::vector<CanFrame>& out) {
  if (!n.addresses(actuator_node(cfg_.leg))) return;
  ++counters_.nmt_commands;
  const NmtState next = nmt_next_state(state_, n.command);
  if (n.command == NmtCommand::kResetNode || n.command == NmtCommand::kResetCommunication) {
    // a reset: the communication state starts again (a fresh E2E reference, no latched setpoint), the
    // boot-up message, then pre-operational; the joints stay where they are (hydraulic lock)
    reset_communication();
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
  // a frozen joint that should move: the servo sees its following error (CiA 402), reports it in the status bit
  // and once by EMCY 0x8611; the EMCY "error reset" when it follows again
  bool following = false;
  if (latched_ && !holding_) {
    const double want[3] = {latched_->d1, latched_->d2, latched_->theta};
    const double have[3] = {at_.d1, at_.d2, at_.theta};
    for (int j = 0; j < 3; ++j)
      following = following || (frozen_[j] && std::abs(want[j] - have[j]) > cfg_.following_tolerance);
  }
  if (following != following_error_) {
    following_error_ = following;
    if (following)
      send_emcy(emcy::kFollowingError, emcy::kRegGeneric, out);
    else if (!watchdog_)
      send_emcy(emcy::kNoError, 0, out);
  }
  Feedback fb;
  fb.d1 = at_.d1, fb.d2 = at_.d2, fb.theta = at_.theta;
  fb.holding = holding_;
  fb.watchdog = watchdog_;
  fb.fault = following_error_;
  counters_.following_errors += following_error_;
  CanFrame f;
  uint8_t counter = feedback_counter_;
  if (fault_active(BoardFault::kStale)) {  // the counter stopped: every feedback repeats it
    counter = stale_counter_;
    ++counters_.stale_frames;
  }
  encode_feedback(cfg_.leg, fb, counter, f, counters_.clamps);
  if (fault_active(BoardFault::kCorrupt)) {
    const double u = static_cast<double>(corrupt_rng_() >> 11) * 0x1.0p-53;  // portable uniform [0, 1)
    if (u < corrupt_fraction_) {
      f.data[0] ^= 0xFF;  // the CRC byte inverted: never the right CRC
      ++counters_.corrupted;
    }
  }
  const std::size_t before = out.size();
  emit(f, out);
  if (out.size() > before) ++counters_.feedback_sent;
  const int load_every = std::max(1, static_cast<int>(std::lround(cfg_.load_period / cfg_.tick)));
  if (++syncs_since_load_ >= load_every) {
    syncs_since_load_ = 0;
    Load l = load_;
    l.counter = feedback_counter_;
    CanFrame lf;
    encode_load(cfg_.leg, l, lf, counters_.clamps);
    emit(lf, out);
  }
}

void ActuatorBoard::on_frame(const CanFrame& f, std::vector<CanFrame>& out) {
  if (fault_active(BoardFault::kBusOff)) {  // off the bus: hears nothing
    ++counters_.ignored;
    return;
  }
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
