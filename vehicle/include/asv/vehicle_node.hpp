// The simulated vehicle node (asv_vehicle): on BODY_STATE k it steps the VehicleModel with the
// LEG_STATE_n of tick k that have arrived (a missing one: that controller is silent, its actuators
// hold), publishes VEHICLE_STATE k and, as a lockstep participant, TICK_ACK k. LEG_COMMAND k's
// reset flag re-establishes the contacts. An observer only: nothing it computes goes back into
// control. See docs/vehicle.md.
#pragma once

#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <optional>
#include <string>

#include "asv/body_state_t.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/leg_command_t.hpp"
#include "asv/leg_state_t.hpp"
#include "asv/tick_assembler.hpp"
#include "asv/vehicle_model.hpp"
#include "asv/vehicle_state_t.hpp"

namespace asv {

struct VehicleNodeOptions {
  std::string name = "vehicle";  // the TICK_ACK participant name
  bool acknowledge = true;       // lockstep participant (false: realtime, no TICK_ACK)
  VehicleConfig model;
};

class VehicleNode {
 public:
  using Clock = std::function<int64_t()>;  // wall clock [us] for `utime`
  VehicleNode(TransportRef transport, VehicleNodeOptions options = {}, Clock clock = wall_clock_us);

  int64_t last_tick() const { return ticks_.last_tick(); }  // tick of the last VEHICLE_STATE (0: none)
  int64_t published() const { return published_; }          // VEHICLE_STATE messages sent
  double max_slip() const { return max_slip_; }             // largest slip of any foot so far [m]
  int64_t silent_leg_ticks() const { return silent_; }      // leg-ticks stepped without a state
  int64_t late_messages() const { return late_; }           // valid leg states / commands for a tick already done
  int64_t resets() const { return resets_; }
  const std::optional<VehicleSnapshot>& last() const { return last_; }
  const VehicleModel& model() const { return model_; }
  const MessageCounters& counters() const { return counters_; }

  // Ticks a leg state or command may be ahead of the last VEHICLE_STATE, and how many ticks may
  // wait at once (bounds the memory a hostile sender can make the node use).
  static constexpr int64_t kMaxAhead = 1000;
  static constexpr std::size_t kMaxPending = 256;

 private:
  // The ticks: BODY_STATE k (the head), the joint setpoints of LEG_STATE_n k (the parts) and LEG_COMMAND
  // k's reset flag (the side record); released at the head (asv/tick_assembler.hpp).
  using Ticks = TickAssembler<body_state_t, JointValues, kNumLegs, bool>;
  void count(TickAdmit a);
  void on_command(const leg_command_t& m);
  void on_leg(const leg_state_t& m, int channel_leg);
  void on_body(const body_state_t& b);
  void on_tick(const Ticks::Tick& t);

  TransportRef lcm_;  // the transport (transport.hpp)
  VehicleNodeOptions opt_;
  Clock clock_;
  MessageCounters counters_;
  Subscriptions subs_;
  VehicleModel model_;
  Ticks ticks_;
  std::optional<Pose> last_pose_;
  std::optional<VehicleSnapshot> last_;
  int64_t published_ = 0, silent_ = 0, late_ = 0, resets_ = 0;
  double max_slip_ = 0.0;
};

// VEHICLE_STATE of tick `tick` from a snapshot.
vehicle_state_t make_vehicle_state(const VehicleSnapshot& s, int64_t tick, double t, int64_t utime);

}  // namespace asv
