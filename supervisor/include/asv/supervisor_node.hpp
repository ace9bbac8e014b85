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
#include "asv/lcm_glue.hpp"
#include "asv/leg_state_t.hpp"
#include "asv/scenario.hpp"
#include "asv/tick_ack_t.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {

struct SupervisorOptions {
  WalkConfig walk;
  Gait gait = Gait::Wave;
  std::vector<ScenarioCommand> commands;  // scenario playback (empty: wait for DRIVER_COMMAND)
  int64_t run_ticks = 0;                  // stop after this many ticks (0: run until told)
  std::vector<std::string> ack_nodes = {"recorder"};  // lockstep participants besides the legs
  std::string name = "supervisor";
};

class SupervisorNode {
 public:
  using Clock = std::function<int64_t()>;  // wall clock [us] for `utime`
  SupervisorNode(lcm::LCM& lcm, SupervisorOptions options, Clock clock = wall_clock_us);

  // Lockstep: publishes tick 1; every further tick starts when tick k is complete.
  void start();
  bool finished() const { return finished_; }
  int64_t tick() const { return sup_.tick(); }
  // Completed ticks (all legs and acknowledgements in).
  int64_t completed() const { return completed_; }
  std::string waiting_for() const;  // who has not answered the current tick (for errors)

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
  void on_leg_state(const leg_state_t& m);
  void on_ack(const tick_ack_t& m);
  void on_driver_command(const driver_command_t& m);
  void check_complete();
  void publish_body_state();
  // Accepts an input (clamping it, with an EVENT); returns false when refused.
  bool accept(const DriverInput& in, int8_t source, int64_t seq, const std::string& who);
  void event(int8_t severity, int16_t kind, int8_t leg, const std::string& text);

  lcm::LCM& lcm_;
  SupervisorOptions opt_;
  Clock clock_;
  MessageCounters counters_;
  Subscriptions subs_;
  WalkSupervisor sup_;
  SupervisorTick last_{};
  ActiveInput active_;
  bool pending_reset_ = false;
  Gait pending_gait_ = Gait::Wave;
  std::size_t next_command_ = 0;
  bool live_ = false;  // a DRIVER_COMMAND took over from the scenario
  PerLeg<bool> leg_in_{};
  PerLeg<int32_t> leg_warnings_{};
  std::set<std::string> acks_in_;
  bool body_published_ = false;
  bool started_ = false;
  bool finished_ = false;
  int64_t completed_ = 0;
  int64_t clamped_ = 0, rejected_ = 0;
};

}  // namespace asv
