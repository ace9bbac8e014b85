// The supervisor node: plays the scenario (or takes DRIVER_COMMAND), runs WalkSupervisor once per
// tick and exchanges LEG_COMMAND / LEG_STATE_n / BODY_STATE / TICK_ACK / EVENT over a transport
// (transport.hpp). It does not know whether the other nodes share its process or not (udpm://).
// Which leg is faulty, its recovery and the safe stop are FaultDetector's decisions (core/,
// docs/fault_tolerance.md): the node feeds it and carries them out; it keeps no per-leg fault state.
// With the leg bus it also listens to the bus and sends the ESTOP (NMT "stop all nodes") when the containment
// cannot hold a leg, and releases it at the operator's reset (docs/legbus.md "ESTOP").
#pragma once

#include <array>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "asv/body_state_t.hpp"
#include "asv/command_auth.hpp"
#include "asv/driver_command_t.hpp"
#include "asv/event_t.hpp"
#include "asv/fault_detector.hpp"
#include "asv/heartbeat_t.hpp"
#include "asv/held_state_t.hpp"
#include "asv/fault_options.hpp"
#include "asv/input_checks.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/leg_state_t.hpp"
#include "asv/legbus/bus.hpp"
#include "asv/scenario.hpp"
#include "asv/tick_ack_t.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {

struct SupervisorDynamics;  // supervisor_dynamics.cpp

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
  // Lockstep: a tick begins no sooner than this after the previous one began (--max-tick-rate: a
  // lockstep run paced for a watcher or an outside tool; the trace does not depend on it). 0: at once.
  int64_t min_tick_period_us = 0;
  // Fault handling (docs/fault_tolerance.md): these go into the FaultDetector's configuration;
  // its realtime allowances and recovery time keep their FaultDetectorConfig defaults.
  int miss_limit = kDefaultMissLimit;     // N consecutive missed states make a leg faulty
  int64_t heartbeat_timeout_us = 350000;  // a leg heard once and then silent this long is faulty
  bool containment = true;                // false (tests only): detect, but keep walking
  bool auto_resume = false;               // resume at once after the recovery
  // asv_sim: the driver calls boundary() when nothing more can arrive and next_tick() to start
  // the next tick (faults are applied in between); latencies are in simulated time.
  bool external_clock = false;
  // The leg bus's ESTOP (docs/legbus.md "ESTOP"): while the tick's LEG_COMMAND orders every leg to hold, a leg
  // whose setpoint frame of that tick carries no hold bit, this many ticks in a row, is driven against the
  // containment: the supervisor stops every node.
  int estop_ticks = 2;
  // A restarted supervisor (docs/fault_tolerance.md "Supervisor restart"): before its first tick it
  // asks for the held BODY_STATE / LEG_COMMAND (REBUILD_REQUEST; the recorder answers) and waits
  // for a state from every leg, rebuilds from them and walks on; fails after rebuild_timeout_us.
  bool rebuild = false;
  int64_t rebuild_timeout_us = 5000000;
  // Lockstep: a participant (--ack) whose TICK_ACK is missing and whose HEARTBEAT has stopped has died;
  // the tick waits up to this long for its restart (a new pid's HEARTBEAT), then goes on without its
  // acknowledgement and reports the gap (EVENT KIND_TIMEOUT, WARNING); one not back by then is not
  // awaited until its HEARTBEAT returns (supervisor_ack_gap.cpp). 0: a missing TICK_ACK fails the run.
  int64_t ack_restart_wait_us = 3000000;
  // The dynamics estimate (docs/dynamics.md "Forces and the ZMP in the controller"; supervisor_dynamics.cpp): each
  // tick's commanded motion through the core's DynamicsModel, published on DYNAMICS before BODY_STATE.
  bool dynamics = false;
  // Authenticated commands (docs/security.md "Authenticated commands"): with a key, DRIVER_COMMAND is taken only
  // signed, on DRIVER_COMMAND_SIGNED; plain ones are refused (counted, rate-limited EVENTs). nullptr: as before.
  std::shared_ptr<const CommandKey> command_key;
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
  int64_t late_leg_states() const { return det_.stats().late_leg_states; }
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
  void pace_next_tick();  // lockstep: next_tick() now, or at min_tick_period_us
  int faulty_mask() const { return det_.faulty_mask(); }
  bool contained() const { return sup_.containment(); }
  const FaultDetector& detector() const { return det_; }

  // The leg buses (docs/legbus.md "ESTOP"), not owned: the supervisor hears every frame on them (the legs'
  // setpoints, an ESTOP sent by another node) and sends NMT on them. `names`: "shared" or "leg1" .. "leg6".
  void attach_leg_buses(std::vector<legbus::Bus*> buses, std::vector<std::string> names);
  // Takes the frames that have arrived on the buses (asv_sim: on each delivery; the process set: from its loop).
  void service_buses();
  // An ESTOP stands (sent by the supervisor or heard on a bus) until the operator's reset releases it.
  bool estop_standing() const { return estop_standing_; }
  int64_t estops_sent() const { return estops_sent_; }

  const MessageCounters& counters() const { return counters_; }
  int64_t clamped_commands() const { return clamped_; }
  int64_t rejected_commands() const { return rejected_; }
  const WalkSupervisor& walk() const { return sup_; }

  // A restarted supervisor (opt.rebuild; supervisor_rebuild.cpp). start() rebuilds once the held
  // output and a state from every leg are in (asking for the former again every 100 ms); until
  // then it does nothing. With the external clock (asv_sim) the rebuilt node stands after its
  // last tick and next_tick() starts the next one.
  bool rebuilt() const { return rebuilt_tick_ >= 0; }
  int64_t rebuilt_tick() const { return rebuilt_tick_; }  // the last tick before the restart
  std::string rebuild_missing() const;                    // what the rebuild still waits for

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
  // Carries out the detector's decisions (WalkSupervisor containment and resume) and reports each
  // with its EVENT, in the order they were taken.
  void report(const std::vector<FaultNotice>& notices);
  // EVENT latency since tick `since_tick` (and, in the process set, wall clock since_utime >= 0)
  void set_latency(event_t& e, int64_t since_tick, int64_t since_utime) const;
  void on_ack(const tick_ack_t& m);
  void on_driver_command(const driver_command_t& m);
  void subscribe_driver_commands();  // supervisor_auth.cpp: DRIVER_COMMAND, signed with a command key
  // Hostile but well-formed input (supervisor_input.cpp; docs/security.md): false when the message
  // is refused by its content, counted per reason (INPUT_REJECTIONS).
  bool admit_leg_state(int leg, const leg_state_t& m);
  bool admit_event(const event_t& m);
  bool admit_heartbeat(const heartbeat_t& h);
  bool admit_ack(const tick_ack_t& m);
  void check_complete();
  // The tick's replies are in (or its boundary has passed): the safe-stop decision, then BODY_STATE.
  void tick_processed();
  void publish_body_state();                     // publishes only: changes no walking or fault state
  void publish_dynamics(const body_state_t& b);  // supervisor_dynamics.cpp: DYNAMICS of the tick, with --dynamics
  void realtime_boundary(int64_t now);
  void finish();
  void fail(const std::string& why);
  // Accepts an input (clamping it, with an EVENT); returns false when refused.
  bool accept(const DriverInput& in, int8_t source, int64_t seq, const std::string& who);
  void event(int8_t severity, int16_t kind, int8_t leg, const std::string& text);
  // the leg bus
  void on_bus_frame(std::size_t bus, const legbus::CanFrame& f);
  void check_estop();            // at the end of each tick (tick_processed)
  void send_nmt_all(bool stop);  // stop (the ESTOP) or start every node, on every bus
  std::string bus_list() const;  // "bus shared" or "buses leg1, ..., leg6"
  // supervisor_rebuild.cpp
  void subscribe_rebuild();
  bool rebuild_step();  // start(): true once rebuilt (or with nothing held: a fresh start)
  void rebuild_leg_state(int leg, const leg_state_t& m);
  void rebuild_now();
  void restart_resume_check();  // tick_processed(): the restart's hold ends once every leg stands
  // supervisor_ack_gap.cpp
  void note_participant(const std::string& name, int64_t pid);
  bool ack_gap(int64_t now);  // poll(): a missing TICK_ACK of a dead participant; true: handled
  bool acks_complete();       // every awaited TICK_ACK is in (the absent are not awaited)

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
  std::set<std::string> acks_in_;
  bool replies_in_ = false;
  bool started_ = false;
  bool finished_ = false;
  std::string failure_;
  std::set<std::string> heard_;   // heartbeat names seen
  PidBinding pids_;               // the pid that speaks for each name (input_checks.hpp)
  int64_t created_us_ = -1;       // monotonic, first poll
  int64_t tick_started_us_ = 0;   // monotonic, when LEG_COMMAND of the current tick went out
  int64_t tick_begun_us_ = 0;     // the same, not moved by the acknowledgements' own timeout
  int64_t paced_due_us_ = -1;     // min_tick_period_us: when the next tick may begin (-1: not waiting)
  int64_t next_boundary_us_ = 0;  // realtime: the next tick's start
  int64_t period_us_ = 10000;
  int64_t overruns_ = 0;
  std::vector<int32_t> latency_us_;  // tick -> sixth leg reply, of the newest kLatencySamples ticks (a ring)
  static constexpr std::size_t kLatencySamples = std::size_t{1} << 17;
  int64_t latency_n_ = 0;
  int64_t completed_ = 0;
  int64_t clamped_ = 0, rejected_ = 0;
  bool complete_ = false;  // external clock: the current tick is complete
  // fault detection: everything the supervisor knows of each leg's health
  FaultDetector det_;
  std::string last_refused_;  // to send one refusal EVENT per distinct command
  std::string unrecovered_;
  // the leg bus (docs/legbus.md "ESTOP")
  std::vector<legbus::Bus*> buses_;
  std::vector<std::string> bus_names_;
  std::vector<legbus::Delivery> bus_in_;
  std::array<bool, kNumLegs> unheld_{};       // a setpoint of the current tick without the hold bit was heard
  std::array<int, kNumLegs> unheld_ticks_{};  // ... on this many ticks in a row of a hold order
  bool estop_standing_ = false;
  int64_t estops_sent_ = 0;
  std::unique_ptr<CommandGate> auth_;  // with a command key (supervisor_auth.cpp)
  // a restarted supervisor (supervisor_rebuild.cpp)
  std::optional<held_state_t> held_;
  std::array<std::optional<leg_state_t>, kNumLegs> rebuild_legs_{};
  int64_t rebuild_seq_ = 0, rebuild_began_us_ = -1, rebuild_asked_us_ = -1;
  int64_t rebuilt_tick_ = -1;
  bool restart_hold_ = false;
  // lockstep participants that died (supervisor_ack_gap.cpp)
  std::map<std::string, std::pair<int64_t, int64_t>> participant_hb_;  // name -> (monotonic us, pid)
  std::map<std::string, int64_t> gap_pid_;                             // pid of each when the gap began
  std::set<std::string> absent_;                                       // not awaited until heard again
  std::map<std::string, int64_t> restarted_us_;                        // when a new pid of each was heard
  int64_t last_complete_us_ = 0;                                       // monotonic, the last complete tick
  int64_t gap_since_us_ = -1;
  int64_t ack_gaps_ = 0;
  std::shared_ptr<SupervisorDynamics> dynamics_;  // supervisor_dynamics.cpp (only with opt_.dynamics)
};

}  // namespace asv
