// One leg controller (leg N of 6): on each LEG_COMMAND it runs the leg's foot trajectory and
// inverse kinematics (LegController) and publishes LEG_STATE_N. It holds by itself when the
// commands stop (docs/fault_tolerance.md "Leg controller hold on silence") and, when allowed,
// obeys FAULT_INJECT (delay, drop, garble its states).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <random>
#include <string>
#include <utility>

#include "asv/command_auth.hpp"
#include "asv/fault_inject_t.hpp"
#include "asv/fault_options.hpp"
#include "asv/ground_contact_t.hpp"
#include "asv/terrain_tile_t.hpp"
#include "asv/input_checks.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/leg_actuators_t.hpp"
#include "asv/leg_command_t.hpp"
#include "asv/leg_state_t.hpp"
#include "asv/legbus/bus.hpp"
#include "asv/legbus/leg_bus_port.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {

struct LegNodeOptions {
  bool allow_fault_injection = false;
  int64_t hold_timeout_us = 250000;  // hold after max(miss_limit ticks, this) without LEG_COMMAND
  int miss_limit = kDefaultMissLimit;
  // Commands older than this (utime against the wall clock) are skipped: the backlog of a
  // process that was stopped (SIGSTOP). 0: never skip.
  int64_t stale_us = 200000;
  std::string name;  // process name in EVENTs (default "legN")
  // With the leg bus: measure LEG_ACTUATORS_N.latency_us, setpoint sent -> feedback received, on `clock` (the wall
  // clock of the process set; asv_sim, whose clock is simulated, leaves it -1).
  bool bus_latency = false;
  // Authenticated commands (docs/security.md "Authenticated commands"): with a key, FAULT_INJECT is taken only
  // signed, on FAULT_INJECT_SIGNED (and still only with allow_fault_injection). nullptr: as before.
  std::shared_ptr<const CommandKey> command_key;
  // On a terrain (docs/terrain.md "The controller on terrain"; leg_terrain.cpp): keep a copy of the elevation map
  // (TERRAIN_TILE), take this foot's contact of each tick (GROUND_CONTACT), search footholds on the map and touch
  // down by contact; FOOTHOLD_PROBE and TOUCHDOWN go out before the tick's LEG_STATE_N. false: the listing's level
  // ground, nothing of this runs.
  bool terrain = false;
  // The path of a foot in the air (asv/foot_trajectory.hpp; docs/dynamics.md "A smooth swing"): the listing's, or
  // the smooth swing, which leaves and meets the ground at rest. Level ground only: not with `terrain`.
  SwingProfile swing = SwingProfile::Listing;
};

class LegNode {
 public:
  using Clock = std::function<int64_t()>;
  using Log = std::function<void(const std::string&)>;
  // `clock`: wall clock for utime; `mono`: the clock of the timers (monotonic, or simulated time).
  LegNode(TransportRef transport, int leg, LegNodeOptions options = {}, Clock clock = wall_clock_us, Clock mono = {},
          Log log = {});
  int leg() const { return ctl_.leg(); }
  int64_t last_tick() const { return last_tick_; }
  const MessageCounters& counters() const { return counters_; }

  // Timers: releases delayed states and holds on silence. wakeup(): next time poll() is due
  // (0: none).
  void poll(int64_t mono_now_us);
  int64_t wakeup() const;
  bool holding() const { return self_hold_; }
  int8_t heartbeat_state() const;
  // In-process freeze (asv_sim): a paused node ignores everything, as a stopped process whose
  // input is lost; after the thaw the gap in the ticks makes it rebuild from the echo.
  void set_paused(bool paused);
  bool paused() const { return paused_; }
  // Faults as FAULT_INJECT would set them (asv_sim uses these directly).
  void inject(const fault_inject_t& f);
  int64_t dropped() const { return dropped_; }
  // terrain (leg_terrain.cpp): the leg's copy of the map, its probes and touchdowns so far
  const ElevationMap& map() const { return map_; }
  int64_t probes() const { return probes_; }

  // The leg bus (docs/legbus.md "The loop"), optional: the tick's joints go to the leg's actuator board as a
  // setpoint frame on `bus` (not owned), and LEG_STATE_N k (unchanged, or MODE_FAULTY on an actuator fault) and
  // LEG_ACTUATORS_N k go out once feedback k has come (service_bus(), when frames arrive) or the wait for it
  // has ended (bus_deadline()).
  void attach_bus(legbus::Bus* bus, const legbus::LegBusPortConfig& config);
  void service_bus();
  void bus_deadline();
  void bus_advance(int64_t now_us);  // the controller node's heartbeat, due by `now_us`
  bool awaiting_feedback() const { return pending_.has_value(); }
  const legbus::LegBusPort* bus_port() const { return port_ ? &*port_ : nullptr; }

 private:
  void on_command(const leg_command_t& m);
  // terrain (leg_terrain.cpp)
  void subscribe_terrain();
  void on_tile(const terrain_tile_t& m);
  void on_contact(const ground_contact_t& m);
  void add_terrain_input(LegTickCommand& cmd) const;
  void publish_terrain(const LegTickResult& r, int64_t tick, double t, Gait gait);
  // A touchdown fault makes the leg report itself faulty (MODE_FAULTY) until its foot is on the ground again (a
  // touchdown by contact, or the plant's contact) or a reset: the supervisor contains on it as on any leg fault
  void track_touchdown_fault(const LegTickCommand& cmd, const LegTickResult& r);
  void on_fault_inject(const fault_inject_t& m);
  // Hostile but well-formed LEG_COMMAND / FAULT_INJECT (leg_input.cpp; docs/security.md): false
  // when refused by content, counted per reason (INPUT_REJECTIONS).
  bool admit_command(const leg_command_t& m);
  bool admit_fault_inject(const fault_inject_t& m);
  void emit(leg_state_t m);
  void send(const leg_state_t& m);
  void event(int8_t severity, int16_t kind, const std::string& text);
  int8_t mode_of(const LegTickResult& r, bool hold) const;

  TransportRef lcm_;  // the transport (transport.hpp)
  LegNodeOptions opt_;
  Clock clock_, mono_;
  Log log_;
  MessageCounters counters_;
  Subscriptions subs_;
  LegController ctl_;
  std::string channel_;
  int64_t last_tick_ = 0;
  int64_t last_cmd_utime_ = -1;  // utime of the last command taken (a fresh run's tick 1 is newer)
  EventBudget refusal_events_;   // refused injections: rate-limited EVENTs
  // with a command key: FAULT_INJECT taken signed only
  std::unique_ptr<CommandGate> auth_;
  double last_t_ = 0.0;
  bool paused_ = false;
  // the last command, for the hold on silence
  std::optional<LegTickCommand> last_cmd_;
  int64_t last_cmd_us_ = -1;
  bool self_hold_ = false;
  int64_t next_hold_us_ = 0;
  // injected faults
  double delay_s_ = 0.0;
  double drop_fraction_ = 0.0;
  bool garble_ = false;
  std::mt19937_64 rng_{1};
  int64_t dropped_ = 0;
  std::deque<std::pair<int64_t, leg_state_t>> delayed_;  // (due, state)
  // terrain (leg_terrain.cpp)
  ElevationMap map_;
  int64_t contact_tick_ = -1;  // the tick of the last GROUND_CONTACT taken
  bool contact_ = false;
  double clearance_ = 0.0;
  int64_t probes_ = 0;
  bool touchdown_fault_ = false;  // since a touchdown fault, until the foot is on the ground (track_touchdown_fault)
  // the leg bus
  void bus_send(const leg_state_t& st, const JointValues& q, bool hold);
  void bus_finish();
  void bus_flush_nmt();
  legbus::Bus* bus_ = nullptr;
  std::optional<legbus::LegBusPort> port_;
  std::optional<leg_state_t> pending_;  // this tick's state, waiting for feedback
  JointValues pending_joints_;
  int64_t setpoint_us_ = -1, feedback_us_ = -1;  // bus_latency: when this tick's setpoint went, its feedback came
  std::string actuators_channel_;
  bool actuator_fault_ = false;
  std::vector<legbus::Delivery> arrived_;
  std::vector<legbus::CanFrame> bus_out_;
};

}  // namespace asv
