// The supervisor's fault detection (docs/fault_tolerance.md): which leg is faulty, when a faulty
// leg is ready again, when the stopping body stands (safe stop) and when walking may resume.
// Pure: no LCM, no clock; monotonic time [us] comes in as an argument, and what it decides comes
// out as FaultNotice values that the supervisor node turns into EVENTs and WalkSupervisor calls
// (begin_containment, resume). One LegHealth per leg holds everything it knows of that leg.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "asv/constants.hpp"
#include "asv/foot_trajectory.hpp"
#include "asv/leg_kinematics.hpp"
#include "asv/types.hpp"

namespace asv {

struct FaultDetectorConfig {
  double dt = thesis::kDeltaTime;  // tick [s]
  // Realtime clock (the process set at a fixed rate): the allowances for the platform below apply.
  // Lockstep and asv_sim: a tick ends when every state that can come has come; no allowance.
  bool realtime = false;
  int miss_limit = 2;                     // this many consecutive missed states make a leg faulty
  int64_t heartbeat_timeout_us = 350000;  // a leg heard once and then silent this long is faulty

  // Realtime allowances (docs/fault_tolerance.md, "Realtime allowances"); each 0 switches it off.
  // The miss_limit-th miss waits this fraction of a tick for that state (a process descheduled for
  // two ticks is late, not dead); a leg still silent then is faulty.
  double miss_grace_ticks = 0.5;
  // Common mode: a boundary where at least `common_mode_min_legs` healthy legs, and at least one in
  // `common_mode_one_in` of them, are late together is a platform stall; its misses do not count
  // for up to this long in a row [s].
  double common_mode_excuse_s = 0.1;
  int common_mode_min_legs = 2;
  int common_mode_one_in = 3;
  // A tick whose LEG_COMMAND went out less than this fraction of a tick before its boundary (the
  // supervisor itself was descheduled): its late states are counted, but are not misses.
  double short_tick_fraction = 0.9;

  // Recovery: a faulty leg is ready again after valid, on-time states in support (and not
  // reporting itself faulty) for this long in a row, and at least `recovery_min_ticks` of them.
  double recovery_s = 0.1;
  int recovery_min_ticks = 2;

  // Containment: the first fault stops the body and every leg holds; false (tests only): detect
  // and report, but keep walking.
  bool containment = true;
  bool auto_resume = false;  // resume at once once every leg is ready and the vehicle stands
  // Safe stop: every body rate below this (m/s, rad/s) and every healthy leg in support.
  double standstill_rate = 1e-3;
};

// One leg state as received (the values of LEG_STATE_n, not yet checked).
struct LegStateSample {
  int leg = 0;  // the leg number the state names
  int64_t tick = 0;
  int sub_phase = 0;  // SubPhase as a number (checked to be 0..3)
  Vec3 foot_earth = Vec3::Zero(), foot_body = Vec3::Zero(), target = Vec3::Zero();
  Vec3 foothold = Vec3::Zero(), old_foothold = Vec3::Zero();
  JointValues joints;
  bool reports_joint_limit = false;  // the leg's own warning: joints beyond the mechanical limits
  bool reports_ik_domain = false;    // the leg's own warning: the linkage cannot close
  bool reports_faulty = false;       // mode FAULTY: the leg declares itself faulty
};

// The one check of a leg state (docs/fault_tolerance.md, "invalid state"): leg number (1..6 and
// the channel's), sub-phase, finite values, joints within the mechanical limits (by 1 mm / 1 mrad)
// unless the leg reports its limit, and a tick neither newer than the supervisor's `tick` nor
// older than the leg's last state `last_tick`. Returns the foot state, or nullopt and `why`.
std::optional<FootState> check_leg_state(int channel_leg, const LegStateSample& s, int64_t tick, int64_t last_tick,
                                         std::string* why);

// Everything the detector knows of one leg.
struct LegHealth {
  bool faulty = false;
  bool in = false;     // its state for the current tick came on time
  bool heard = false;  // a valid state (on time or late) came since the current tick began
  bool wait = false;   // lockstep: a faulty leg that answered: the tick waits for it
  int missed = 0;      // consecutive missed states
  int good = 0;        // faulty: consecutive on-time valid states in support
  bool grace = false;  // realtime: the miss_limit-th miss waits until grace_until_us
  int64_t grace_until_us = 0, grace_tick = 0;
  bool warn_joint_limit = false, warn_ik_domain = false;  // of its last on-time state
  int64_t fault_tick = -1;                                // when it became faulty
  int64_t inject_tick = -1, inject_utime = -1;            // last injection announced (-1: none)
  int64_t restart_tick = -1, restart_utime = -1;          // last restart of its process (-1: none)
  int64_t heartbeat_us = -1, pid = -1;                    // its last HEARTBEAT (monotonic; -1: never)
  // an invalid state for the current tick came (why; empty: none): it faults the leg only when the
  // tick ends without a valid one (an extra, foreign copy must not fault a leg that answers)
  std::string invalid;
};

// A decision of the detector, in the order it was taken.
struct FaultNotice {
  enum class Kind {
    LegFault,        // `leg` is faulty because of `cause`
    LegRecovered,    // `leg` is ready again (faulty since `fault_tick`)
    EveryLegReady,   // the last faulty leg recovered; walking resumes later
    SafeStop,        // the body stands with every healthy leg in support
    WalkingResumed,  // end the containment now (WalkSupervisor::resume); `cause`: who resumed it
  };
  Kind kind = Kind::LegFault;
  int64_t tick = 0;  // the detector's tick when it was decided
  int leg = 0;       // 1..6 for LegFault and LegRecovered, else 0
  std::string cause;
  // The start of the latency the EVENT reports: the injection (LegFault), the restart
  // (LegRecovered), the first fault (SafeStop, WalkingResumed); -1: unknown. `since_utime` is the
  // wall clock of that start when an EVENT announced it (-1: count ticks).
  int64_t since_tick = -1, since_utime = -1;
  int64_t fault_tick = -1;          // LegRecovered
  bool begins_containment = false;  // LegFault: the first fault: WalkSupervisor::begin_containment
  bool standing = false;            // EveryLegReady: the safe stop was reached already
};

struct FaultStats {
  int64_t late_leg_states = 0, late_ticks = 0;  // realtime
  int64_t common_mode_ticks = 0;                // realtime: boundaries excused as common mode
  int64_t short_ticks = 0;                      // realtime: late states of short ticks not counted
  int64_t graced = 0;                           // realtime: misses forgiven within the grace
};

// What the detector makes of a leg state.
struct LegStateVerdict {
  bool rejected = false;  // invalid: count it, do not use it
  bool update = false;    // newer than the supervisor's copy: WalkSupervisor::update_leg(state)
  bool on_time = false;   // the state of the current tick (first of it): the tick may be complete
  FootState state;
};

class FaultDetector {
 public:
  explicit FaultDetector(const FaultDetectorConfig& config);

  const FaultDetectorConfig& config() const { return config_; }
  int64_t tick() const { return tick_; }
  bool started() const { return tick_ > 0; }

  // --- the tick ---
  // Faulty legs that did not answer the current tick, not even late (bit leg-1): their actuators
  // hold, so WalkSupervisor::set_locked before the next step().
  int silent_faulty_mask() const;
  // Tick `tick` begins: its LEG_COMMAND goes out at `now_us`.
  void begin_tick(int64_t tick, int64_t now_us);
  // A state on channel LEG_STATE_<leg>; `last_tick` is the tick of the supervisor's copy.
  LegStateVerdict on_leg_state(int leg, const LegStateSample& s, int64_t last_tick);
  // A state on LEG_STATE_<leg> that its receiver refused by content before the detector (the wrong
  // leg, times that do not fit, ...): like an invalid state, it faults the leg only when it was for
  // the current tick and the tick ends without a valid state.
  void invalid_state(int leg, int64_t tick, const std::string& why);
  // Lockstep: every awaited leg has answered the current tick.
  bool replies_complete() const;
  // The end of the current tick in asv_sim (nothing more can arrive): every silent leg misses,
  // without a grace.
  void boundary();
  // A realtime boundary at `now_us`: silent legs miss, with the realtime allowances.
  void realtime_boundary(int64_t now_us);
  // Lockstep process set: no state within the reply timeout; every awaited silent leg is faulty.
  void reply_timeout(const std::string& why);
  // The tick's replies are processed (before its BODY_STATE): the safe-stop decision (and the
  // --auto-resume it may allow) on the body rates and the legs in support (bit leg-1).
  void tick_processed(const BodyRates& rates, int supporting_mask);

  // --- commands ---
  // Containment refuses motion commands while a leg is faulty and until the safe stop.
  bool refuses_motion() const;
  // A motion command got past refuses_motion(): it resumes walking when every leg is ready.
  void motion_command(const std::string& who);

  // --- timers and other inputs ---
  // The grace deadlines that have passed, and legs heard once whose heartbeat stopped.
  void poll(int64_t now_us);
  std::optional<int64_t> next_deadline() const;  // the earliest grace deadline [us]
  void heartbeat(int leg, int64_t pid, int64_t now_us);
  // An EVENT announced an injection into `leg` (or its process dying), or a restart of it.
  void injection(int leg, int64_t utime);
  void restart(int leg, int64_t utime);

  // --- results ---
  // The decisions since the last call, oldest first.
  std::vector<FaultNotice> take_notices();
  const LegHealth& leg(int leg) const { return legs_[leg - 1]; }
  bool awaited(int leg) const;  // lockstep: the tick waits for this leg
  int faulty_mask() const;
  int late_mask() const;  // healthy legs whose state for the current tick has not come
  bool containment() const { return containing_; }
  bool safe_stop() const { return containing_ && safe_stop_; }
  bool resume_pending() const { return resume_pending_; }
  int64_t fault_start_tick() const { return fault_start_tick_; }
  const FaultStats& stats() const { return stats_; }

 private:
  // A missed state of leg i+1: at_once makes it faulty now; may_wait (a realtime boundary at
  // now_us) lets the miss_limit-th miss wait for the grace.
  void miss(int i, const std::string& why_if_fault, bool at_once, bool may_wait, int64_t now_us);
  void declare_fault(int i, const std::string& why);
  void end_invalid(int i);
  void recover(int i);
  void resume(const std::string& why);
  void note(FaultNotice n);

  FaultDetectorConfig config_;
  int64_t period_us_ = 10000;
  int recovery_ticks_ = 2;
  int64_t tick_ = 0;
  int64_t command_us_ = 0;  // when LEG_COMMAND of the current tick went out
  PerLeg<LegHealth> legs_{};
  int64_t fault_start_tick_ = -1;  // the containment began (first fault)
  bool containing_ = false;        // WalkSupervisor is in containment
  bool safe_stop_ = false;         // SafeStop noticed for this containment
  bool resume_pending_ = false;    // every leg ready: the next motion command resumes
  int64_t common_streak_ = 0;
  FaultStats stats_;
  std::vector<FaultNotice> notices_;
};

}  // namespace asv
