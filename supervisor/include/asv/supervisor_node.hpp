// The supervisor node: plays the scenario (or takes DRIVER_COMMAND), runs WalkSupervisor once per
// tick and exchanges LEG_COMMAND / LEG_STATE_n / BODY_STATE / TICK_ACK / EVENT over an lcm::LCM
// handle. It does not know whether the other nodes share its process (memq://) or not (udpm://).
#pragma once

#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "asv/body_state_t.hpp"
#include "asv/driver_command_t.hpp"
#include "asv/event_t.hpp"
#include "asv/heartbeat_t.hpp"
#include "asv/fault_options.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/leg_state_t.hpp"
#include "asv/scenario.hpp"
#include "asv/tick_ack_t.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {

struct SupervisorOptions {
  WalkConfig walk;
  Gait gait = Gait::Wave;
  std::vector<ScenarioCommand> commands;              // scenario playback (empty: wait for DRIVER_COMMAND)
  int64_t run_ticks = 0;                              // stop after this many ticks (0: run until told)
  std::vector<std::string> ack_nodes = {"recorder"};  // lockstep participants besides the legs
  std::string name = "supervisor";
  // Clock: lockstep (tick k+1 once tick k is complete) or realtime (a tick every dt of wall clock;
  // late leg states are counted and the last good one is used).
  bool realtime = false;
  // Process set only (poll()): heartbeat names to wait for before tick 1, and how long.
  std::vector<std::string> wait_for;
  int64_t start_timeout_us = 10000000;
  // Lockstep: a leg state missing for this long makes the leg faulty; a missing acknowledgement
  // ends the run (EVENT KIND_TIMEOUT). 0: wait forever.
  int64_t reply_timeout_us = 0;
  // Fault handling (docs/fault_tolerance.md)
  int miss_limit = kDefaultMissLimit;     // N consecutive missed states make a leg faulty
  int64_t heartbeat_timeout_us = 350000;  // a leg heard once and then silent this long is faulty
  bool containment = true;                // false (tests only): detect, but keep walking
  bool auto_resume = false;               // resume at once after the recovery
  // asv_sim: the driver calls boundary() when nothing more can arrive and next_tick() to start
  // the next tick (faults are applied in between); latencies are in simulated time.
  bool external_clock = false;
};

// The options a scenario file sets: walking configuration, gait, commands, ticks.
SupervisorOptions supervisor_options(const Scenario& sc);

class SupervisorNode {
 public:
  using Clock = std::function<int64_t()>;  // wall clock [us] for `utime`
  SupervisorNode(TransportRef transport, SupervisorOptions options, Clock clock = wall_clock_us);

  // Publishes tick 1. Lockstep: every further tick starts when tick k is complete. Realtime: poll()
  // starts a tick every dt.
  void start();
  // Timers of the process set (monotonic clock): the start once every `wait_for` heartbeat is in,
  // realtime ticks, lockstep reply timeouts. `wakeup()` is when poll() must next be called.
  void poll(int64_t mono_now_us);
  int64_t wakeup() const;
  bool started() const { return started_; }
  bool finished() const { return finished_; }
  bool failed() const { return !failure_.empty(); }
  const std::string& failure() const { return failure_; }
  // After finished(): a leg that was still faulty (the run did not recover from every fault).
  const std::string& unrecovered() const { return unrecovered_; }
  // realtime statistics (docs/processes.md --stats-json)
  std::string stats_json() const;
  int64_t late_leg_states() const { return late_leg_states_; }
  int64_t tick() const { return sup_.tick(); }
  // Completed ticks (all legs and acknowledgements in).
  int64_t completed() const { return completed_; }
  std::string waiting_for() const;  // who has not answered the current tick (for errors)

  // external_clock (asv_sim): the end of the current tick; legs that have not answered miss
  // their state (as at a realtime boundary). Fails when an acknowledgement is what is missing.
  void boundary();
  bool tick_complete() const { return complete_; }
  // Starts the next tick (or finishes the run).
  void next_tick();
  int faulty_mask() const;
  bool contained() const { return sup_.containment(); }

  const MessageCounters& counters() const { return counters_; }
  int64_t clamped_commands() const { return clamped_; }
  int64_t rejected_commands() const { return rejected_; }
  const WalkSupervisor& walk() const { return sup_; }

 private:
  struct ActiveInput {
    DriverInput input;
    int8_t source = body_state_t::SOURCE_NONE;
    int64_t seq = 0;
    bool clamped = false;
  };
  void run_tick();
  void on_leg_state(int leg, const leg_state_t& m);
  void on_event(const event_t& m);
  void on_heartbeat(const heartbeat_t& h);
  void miss(int leg, const std::string& why_if_fault, bool at_once);
  void declare_fault(int leg, const std::string& why);
  // EVENT latency since tick `since_tick` (and, in the process set, wall clock since_utime >= 0)
  void set_latency(event_t& e, int64_t since_tick, int64_t since_utime) const;
  void recover(int leg);
  void resume_walking(const std::string& why);
  bool required(int i) const { return !faulty_[i] || wait_leg_[i]; }
  void check_safe_stop();
  void on_ack(const tick_ack_t& m);
  void on_driver_command(const driver_command_t& m);
  void check_complete();
  void publish_body_state();
  void realtime_boundary(int64_t now);
  void finish();
  void fail(const std::string& why);
  // Accepts an input (clamping it, with an EVENT); returns false when refused.
  bool accept(const DriverInput& in, int8_t source, int64_t seq, const std::string& who);
  void event(int8_t severity, int16_t kind, int8_t leg, const std::string& text);

  TransportRef lcm_;  // the transport (transport.hpp)
  SupervisorOptions opt_;
  Clock clock_;
  MessageCounters counters_;
  Subscriptions subs_;
  WalkSupervisor sup_;
  SupervisorTick last_{};
  ActiveInput active_;
  DriverInput active_raw_;  // the active command as received (before clamping)
  bool pending_reset_ = false;
  Gait pending_gait_ = Gait::Wave;
  std::size_t next_command_ = 0;
  bool live_ = false;  // a DRIVER_COMMAND took over from the scenario
  PerLeg<bool> leg_in_{};
  PerLeg<int32_t> leg_warnings_{};
  std::set<std::string> acks_in_;
  bool replies_in_ = false;
  bool started_ = false;
  bool finished_ = false;
  std::string failure_;
  std::set<std::string> heard_;   // heartbeat names seen
  int64_t created_us_ = -1;       // monotonic, first poll
  int64_t tick_started_us_ = 0;   // monotonic, when LEG_COMMAND of the current tick went out
  int64_t next_boundary_us_ = 0;  // realtime: the next tick's start
  int64_t period_us_ = 10000;
  int64_t late_leg_states_ = 0, late_ticks_ = 0, overruns_ = 0;
  std::vector<int32_t> latency_us_;  // tick -> sixth leg reply
  int64_t completed_ = 0;
  int64_t clamped_ = 0, rejected_ = 0;
  bool complete_ = false;  // external clock: the current tick is complete
  // faults
  PerLeg<bool> faulty_{};
  PerLeg<int> missed_{};  // consecutive missed states
  PerLeg<int> good_{};    // consecutive in-time valid states in support while faulty
  PerLeg<bool> wait_leg_{};
  PerLeg<bool> state_heard_{};  // a valid state (on time or late) came since the last tick began            //
                                // lockstep: wait for a faulty leg that answered the last tick
  PerLeg<int64_t> inject_tick_{}, inject_utime_{};    // last injection (-1: none)
  PerLeg<int64_t> restart_tick_{}, restart_utime_{};  // last restart of its process (-1: none)
  PerLeg<int64_t> fault_tick_{};
  PerLeg<int64_t> hb_last_us_{}, hb_pid_{};  // monotonic; -1: never heard
  int64_t fault_start_tick_ = -1;            // containment began (first fault)
  bool safe_stop_ = false;                   // KIND_SAFE_STOP sent for this containment
  bool resume_pending_ = false;              // every leg recovered: the next motion command resumes
  std::string last_refused_;
  std::string unrecovered_;
  int64_t common_streak_ = 0, common_mode_ticks_ = 0, short_ticks_ = 0, graced_ = 0;
  PerLeg<int64_t> grace_until_{},
      grace_tick_{};  // realtime: the N-th miss waits half a tick (0: none)  // realtime: ticks where most legs were
                      // late together           // to send one refusal EVENT per distinct command
};

}  // namespace asv
