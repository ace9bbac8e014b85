// One leg's actuator board on the leg bus (docs/legbus.md "The actuator side"): a CANopen node (node ID = leg)
// driving the leg's three actuators d1, d2 and theta. Pure: frames in, frames out, time as an argument.
//  - NMT: boot-up heartbeat, then pre-operational; PDOs only while operational (CiA 301). Stop (the ESTOP is
//    "stop all nodes") and pre-operational hold the joints where they are (hydraulic lock) and send no feedback.
//  - Setpoint frames (RPDO1) are checked by the E2E profile 2 receiver; on SYNC the board latches the newest valid
//    setpoint received since the last SYNC (cyclic synchronous position, as in CiA 402), and the servo moves the
//    joints toward it within the tick, each at most at its maximum rate (servo_step). The setpoint's hold bit
//    (the controller's containment) is information, not a lock: a held leg still places a foot straight down.
//  - Watchdog: no valid setpoint for `watchdog_syncs` SYNCs in a row -> hold (hydraulic lock) and one EMCY
//    (0x8250, RPDO timeout), and the E2E receiver forgets its reference (the next setpoint, from a restarted
//    controller say, counts as the first); a valid setpoint ends the hold and sends the EMCY "error reset".
//  - After each SYNC while operational: one feedback frame (TPDO1) with the measured joints (quantised by the
//    frame's fields), tagged with the latched setpoint's counter (the tick k mod 16; the board's own next
//    counter when no setpoint came), and, every `load_period`, the load frame (TPDO2).
//  - Heartbeat (0x700 + node) every `heartbeat_period` of the time given to advance(), in every NMT state.
//  - Bus faults (docs/legbus.md "Faults"), injected with inject() and ended by their duration or clear_faults():
//    silence (the node sends nothing), a stuck joint (it stays where it stands; the board sees its following
//    error and reports it), corrupt protected frames (a seeded share of the feedback frames with a bad CRC), a
//    stale E2E counter, bus-off (neither sends nor receives, the joints locked; rejoins after the fault's
//    duration with a fresh communication state, boot-up and the EMCY "recovered from bus-off"). Babbling is not
//    the board's: a Babbler endpoint (babbler.hpp) floods the bus.
#pragma once

#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "asv/leg_kinematics.hpp"
#include "asv/legbus/canopen.hpp"
#include "asv/legbus/codec.hpp"
#include "asv/legbus/e2e.hpp"

namespace asv::legbus {

// The actuators' position servo: reaches the latched setpoint within the tick unless a joint would have to move
// faster than its maximum rate (then it moves at that rate). The rates cover every shipped scenario, including the
// listing's re-initialisation (a reset moves joints up to 0.10 m in one tick); walking needs at most 1.5 m/s on
// d1, 1.1 m/s on d2 and 1.2 rad/s on theta (docs/legbus.md "The actuator side").
struct ServoModel {
  double max_rate_d1 = 15.0;     // m/s
  double max_rate_d2 = 15.0;     // m/s
  double max_rate_theta = 15.0;  // rad/s
};
JointValues servo_step(const JointValues& at, const JointValues& target, const ServoModel& servo, double dt);

// A bus fault of one board (docs/legbus.md "Faults").
enum class BoardFault : uint8_t { kSilence, kStuck, kCorrupt, kStale, kBusOff };
inline constexpr int kBoardFaultKinds = 5;
const char* board_fault_name(BoardFault f);  // "silence", "stuck", "corrupt", "stale", "bus-off"

struct BoardFaultSpec {
  BoardFault kind = BoardFault::kSilence;
  int joint = 0;          // kStuck: 0 = d1, 1 = d2, 2 = theta
  double fraction = 1.0;  // kCorrupt: probability that a protected frame carries a bad CRC, 0..1
  uint64_t seed = 1;      // kCorrupt: std::mt19937_64 seed
  double duration = 0.0;  // s on the board's clock; 0: until clear_faults() (kBusOff needs > 0: the rejoin time)
};

struct ActuatorBoardConfig {
  int leg = 1;         // 1..6 (the node ID)
  double tick = 0.01;  // s, the SYNC period (the servo moves this long after each SYNC)
  ServoModel servo;
  int watchdog_syncs = 3;             // SYNCs without a valid setpoint before the hydraulic lock
  double following_tolerance = 1e-3;  // m, rad: a stuck joint farther than this from its target is a following
                                      // error (the feedback's fault bit, EMCY 0x8611)
  double heartbeat_period = 0.1;      // s (CiA 301 producer heartbeat time)
  double load_period = 0.1;           // s, the load frame
  double bitrate = 1e6;               // bit/s of the board's bus (the frame time of a babbling node, babbler.hpp)
};

class ActuatorBoard {
 public:
  // `initial`: where the joints stand at power-up. Throws std::invalid_argument for a leg outside 1..6 or a
  // non-positive tick.
  ActuatorBoard(const ActuatorBoardConfig& config, const JointValues& initial);

  // Time [us] on the board's clock: heartbeats that fall due up to `now_us` go to `out`. The first call sends the
  // boot-up heartbeat.
  void advance(int64_t now_us, std::vector<CanFrame>& out);
  // A frame seen on the bus; what the board answers (feedback and load after SYNC, boot-up after a reset) goes to
  // `out`. Frames for other nodes are ignored; malformed ones are counted by reason.
  void on_frame(const CanFrame& f, std::vector<CanFrame>& out);
  // The load the plant computes for this leg (docs/legbus.md "The load frame"), sent in the next load frames.
  void set_load(const Load& load) { load_ = load; }

  // Fault injection hooks for the bus-fault scenarios (docs/legbus.md): a frozen joint stops following.
  void freeze_joint(int joint, bool frozen);  // 0 = d1, 1 = d2, 2 = theta

  // A bus fault from the board's time `now_us` (the last advance()); it ends after its duration (checked in
  // advance()) or at clear_faults(). Throws std::invalid_argument for a joint outside 0..2, a fraction outside
  // 0..1, a negative duration or a bus-off without one. What the board sends at once (nothing but at a rejoin)
  // goes to `out`.
  void inject(const BoardFaultSpec& fault, std::vector<CanFrame>& out);
  // Every fault ends now (a bus-off node rejoins: boot-up, EMCY 0x8140).
  void clear_faults(std::vector<CanFrame>& out);
  bool fault_active(BoardFault f) const { return faults_[static_cast<int>(f)].active; }
  bool any_fault() const;

  const JointValues& position() const { return at_; }
  NmtState state() const { return state_; }
  bool holding() const { return holding_; }
  bool watchdog_tripped() const { return watchdog_; }

  struct Counters {
    uint64_t syncs = 0;             // SYNCs processed while operational
    uint64_t latched = 0;           // SYNCs that latched a fresh setpoint
    uint64_t missed_setpoints = 0;  // SYNCs without one
    uint64_t watchdog_trips = 0;
    uint64_t emcy_sent = 0;
    uint64_t nmt_commands = 0;  // NMT commands addressed to this node (or to all)
    uint64_t feedback_sent = 0;
    uint64_t rejected_other = 0;    // malformed NMT / SYNC frames
    ClampCounts clamps;             // measured values clamped by the feedback encoder
    uint64_t suppressed = 0;        // frames not sent: silence or bus-off
    uint64_t ignored = 0;           // frames not received: bus-off
    uint64_t corrupted = 0;         // protected frames sent with a bad CRC
    uint64_t stale_frames = 0;      // feedback frames sent with the stopped counter
    uint64_t following_errors = 0;  // feedback frames reporting a stuck joint's following error
    uint64_t bus_off_rejoins = 0;
  };
  const Counters& counters() const { return counters_; }
  const e2e::Counters& setpoint_checks() const { return setpoint_rx_.counters(); }  // every setpoint frame, by outcome

 private:
  void on_sync(std::vector<CanFrame>& out);
  void on_nmt(const Nmt& n, std::vector<CanFrame>& out);
  void send_emcy(uint16_t code, uint8_t reg, std::vector<CanFrame>& out);
  void send_heartbeat(std::vector<CanFrame>& out);
  // every frame the board sends goes through here: silence and bus-off keep it off the bus
  void emit(const CanFrame& f, std::vector<CanFrame>& out);
  void end_fault(BoardFault f, std::vector<CanFrame>& out);
  void rejoin(std::vector<CanFrame>& out);
  void reset_communication();

  ActuatorBoardConfig cfg_;
  JointValues at_;
  NmtState state_ = NmtState::kBootUp;
  bool booted_ = false;
  int64_t next_heartbeat_us_ = 0;
  e2e::Receiver setpoint_rx_;
  std::optional<DecodedSetpoint> pending_;  // the newest valid setpoint since the last SYNC
  std::optional<Setpoint> latched_;
  uint8_t feedback_counter_ = 0;
  int missed_ = 0;
  bool holding_ = false, watchdog_ = false;
  bool frozen_[3] = {false, false, false};
  int syncs_since_load_ = 0;
  Load load_;
  Counters counters_;
  // bus faults
  struct ActiveFault {
    bool active = false;
    int64_t until_us = -1;  // -1: until clear_faults()
  };
  ActiveFault faults_[kBoardFaultKinds];
  int stuck_joint_ = -1;  // the joint the kStuck fault froze (freeze_joint() apart)
  double corrupt_fraction_ = 0.0;
  std::mt19937_64 corrupt_rng_{1};
  uint8_t stale_counter_ = 0;
  bool following_error_ = false;
  int64_t now_us_ = 0;
};

}  // namespace asv::legbus
