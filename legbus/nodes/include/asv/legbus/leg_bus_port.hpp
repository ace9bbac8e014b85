// A leg controller's end of the leg bus (docs/legbus.md "The loop"): node 0x10 + leg. Pure: frames in, frames out.
//  - setpoint(k, q): the setpoint frame of tick k, its E2E counter k mod 16 (the tick tag);
//  - on_frame(): feedback of its leg (E2E profile 2 check), the actuator node's heartbeat and EMCY, the load frame;
//  - end_tick(k, commanded): what tick k's feedback says (valid, measured joints, tracking error), and the
//    actuator-fault rule: a fault after `fault_ticks` ticks in a row whose feedback is missing, repeats the last
//    counter (a stale node), reports an actuator fault or the watchdog, or misses the setpoint as sent by more than
//    the tracking tolerance; or after `reject_ticks` ticks in a row whose feedback was corrupt (bad CRC or length;
//    a corrupt frame now and then is counted, not a fault: reject_ticks_for() makes 0.1^N x ticks per hour
//    < 0.01, N = 8 at 100 Hz); cleared by one good tick. A tick whose feedback the E2E check rejected only for
//    its sequence (resynchronising after lost frames) is neither;
//  - nmt_request(): the NMT command the controller sends to its node: start after the node's boot-up (or whenever
//    it reports pre-operational), reset node to recover from an actuator fault (again every `nmt_retry_ticks` while
//    the node stays silent). A stopped node (the ESTOP) is left stopped until clear_estop(), an NMT start of it by
//    another node (the supervisor's release: start all nodes) or its operational heartbeat.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "asv/leg_kinematics.hpp"
#include "asv/legbus/canopen.hpp"
#include "asv/legbus/codec.hpp"
#include "asv/legbus/e2e.hpp"

namespace asv::legbus {

// The corrupt-frame rule's N (docs/legbus.md "Faults"): the least N with fraction^N x ticks per hour < false
// faults per hour, for independent corruption of each frame with probability `fraction` (0.1) and 0.01 false faults
// an hour: 8 at 100 Hz (0.1^8 x 360,000 = 0.0036), 9 at 1 kHz (0.1^9 x 3,600,000 = 0.0036). Throws
// std::invalid_argument for a rate <= 0 or a fraction outside (0, 1).
int reject_ticks_for(double tick_rate_hz, double fraction = 0.1, double false_faults_per_hour = 0.01);

struct LegBusPortConfig {
  int leg = 1;
  double tolerance_d1 = 1e-3;     // m: tracking tolerance (the feedback's resolution is 1e-5 m)
  double tolerance_d2 = 1e-3;     // m
  double tolerance_theta = 1e-3;  // rad (resolution 1e-4 rad)
  int fault_ticks = 2;            // bad ticks in a row before an actuator fault
  int reject_ticks = 8;           // ticks in a row with corrupt feedback before an actuator fault (reject_ticks_for)
  int startup_ticks = 50;         // ticks the node may take to become operational and answer before a fault
  int nmt_retry_ticks = 20;       // while faulty and silent: the reset again after this many ticks
  double heartbeat_period = 0.1;  // s, the controller node's own heartbeat
};

enum class PortFault : uint8_t { kNone, kMissing, kRejected, kTracking, kReported, kNotStarted, kStale };
const char* port_fault_name(PortFault f);

struct PortTick {
  int64_t tick = 0;
  bool feedback_valid = false;  // feedback k arrived, passed E2E and carries tick k's tag
  JointValues sent;             // the setpoint of tick k as encoded (clamped to the fields)
  JointValues measured;         // feedback k, or the newest valid feedback
  JointValues tracking_error;   // measured - commanded (the unclamped joints)
  bool holding = false, watchdog = false, reported_fault = false;  // feedback status bits
  PortFault bad = PortFault::kNone;                                // why this tick was bad (kNone: good)
  bool actuator_fault = false;                                     // the fault state after this tick
  PortFault fault_cause = PortFault::kNone;                        // what raised the current fault
  int bad_ticks = 0;
  Load load;  // the newest load frame
};

class LegBusPort {
 public:
  explicit LegBusPort(const LegBusPortConfig& config);  // throws std::invalid_argument for a leg outside 1..6

  CanFrame setpoint(int64_t tick, const JointValues& q, bool hold, bool support);
  void on_frame(const CanFrame& f);
  bool has_feedback(int64_t tick) const;  // feedback tagged with tick k's counter accepted since setpoint(k)
  PortTick end_tick(int64_t tick, const JointValues& commanded);
  std::optional<CanFrame> nmt_request();
  void advance(int64_t now_us, std::vector<CanFrame>& out);  // the controller node's heartbeat
  // The operator cleared the ESTOP: the node is started again.
  void clear_estop() {
    estop_seen_ = false;
    start_pending_ = true;
  }

  std::optional<NmtState> node_state() const { return node_state_; }
  bool actuator_fault() const { return fault_; }

  struct Counters {
    uint64_t setpoints_sent = 0;
    uint64_t frames_received = 0;   // frames of this leg's actuator node (feedback, load, heartbeat, EMCY)
    uint64_t missing_feedback = 0;  // ticks without a valid feedback of that tick
    uint64_t emcy = 0;
    uint64_t load_frames = 0;
    uint64_t nmt_sent = 0;
    uint64_t faults = 0;     // actuator faults declared
    uint64_t malformed = 0;  // frames of this leg that do not parse (heartbeat, EMCY, load)
    ClampCounts clamps;      // setpoint values clamped to their fields
  };
  const Counters& counters() const { return counters_; }
  const e2e::Counters& feedback_checks() const { return feedback_rx_.counters(); }
  const std::vector<Emcy>& emcy_history() const { return emcy_history_; }  // the last 16

 private:
  LegBusPortConfig cfg_;
  e2e::Receiver feedback_rx_;
  int64_t tick_ = 0;
  uint8_t tag_ = 0;
  JointValues sent_;
  std::optional<DecodedFeedback> feedback_;  // for the current tick
  std::optional<Feedback> newest_;
  bool rejected_this_tick_ = false;
  bool corrupt_this_tick_ = false;   // a feedback frame with a bad CRC or length
  bool repeated_this_tick_ = false;  // a feedback frame repeating the last counter
  int rejected_ticks_ = 0;           // ticks in a row with corrupt feedback
  int bad_ticks_ = 0;
  bool armed_ = false;  // the node has answered once since start or the last reset
  int ticks_unarmed_ = 0;
  bool fault_ = false;
  PortFault cause_ = PortFault::kNone;
  std::optional<NmtState> node_state_;
  bool start_pending_ = false, reset_pending_ = false, estop_seen_ = false;
  int ticks_since_reset_ = 0;
  Load load_;
  std::vector<Emcy> emcy_history_;
  int64_t next_heartbeat_us_ = -1;
  Counters counters_;
};

}  // namespace asv::legbus
