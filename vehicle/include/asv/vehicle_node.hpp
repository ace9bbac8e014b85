// The simulated vehicle node (asv_vehicle): on BODY_STATE k it steps the VehicleModel with the
// LEG_STATE_n of tick k that have arrived (a missing one: that controller is silent, its actuators
// hold), publishes VEHICLE_STATE k and, as a lockstep participant, TICK_ACK k. LEG_COMMAND k's
// reset flag re-establishes the contacts. An observer only: nothing it computes goes back into
// control. See docs/vehicle.md.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <lcm/lcm-cpp.hpp>
#include <optional>
#include <string>

#include "asv/command_auth.hpp"
#include "asv/body_state_t.hpp"
#include "asv/can_fault_inject_t.hpp"
#include "asv/input_checks.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/leg_command_t.hpp"
#include "asv/leg_state_t.hpp"
#include "asv/legbus/actuator_board.hpp"
#include "asv/legbus/babbler.hpp"
#include "asv/legbus/bus.hpp"
#include "asv/mujoco_plant.hpp"
#include "asv/dynamics_t.hpp"
#include "asv/plant_state_t.hpp"
#include "asv/tick_assembler.hpp"
#include "asv/rigid_fit.hpp"
#include "asv/vehicle_fit_t.hpp"
#include "asv/vehicle_model.hpp"
#include "asv/vehicle_state_t.hpp"

namespace asv {

struct VehicleNodeOptions {
  std::string name = "vehicle";  // the TICK_ACK participant name
  bool acknowledge = true;       // lockstep participant (false: realtime, no TICK_ACK)
  VehicleConfig model;
  // Obey CAN_FAULT_INJECT (the leg bus's faults, docs/legbus.md "Faults"); otherwise it is counted as rejected
  // and answered by one WARNING EVENT per injection.
  bool allow_fault_injection = false;
  // Authenticated commands (docs/security.md "Authenticated commands"): with a key, CAN_FAULT_INJECT is taken only
  // signed, on CAN_FAULT_INJECT_SIGNED (and still only with allow_fault_injection). nullptr: as before.
  std::shared_ptr<const CommandKey> command_key;
  // The process (asv_vehicle): a CAN fault waits for begin_tick() (the next LEG_COMMAND), so that it starts with a
  // tick as in asv_sim, where bus_advance() is called once at each tick's start; bus_advance() alone then only
  // serves the heartbeats and the babble.
  bool can_faults_at_tick_start = false;
  // The physical plant beside the kinematic one (docs/dynamics.md): "kinematic" (none) or "mujoco" (MujocoPlant on
  // the same joints, PLANT_STATE every tick before TICK_ACK). Its dt is plant_config.dt.
  std::string plant = "kinematic";
  MujocoPlantConfig plant_config;
  // The supervisor's dynamics estimate is on (--dynamics; docs/dynamics.md): with the leg bus, the boards' load frames
  // carry the actuator loads of DYNAMICS of the tick instead of the static estimate (vehicle_dynamics_loads.cpp).
  bool dynamics_loads = false;
};

class VehicleNode {
 public:
  using Clock = std::function<int64_t()>;  // wall clock [us] for `utime`
  // Throws std::runtime_error when the physical plant's model cannot be loaded.
  VehicleNode(TransportRef transport, VehicleNodeOptions options = {}, Clock clock = wall_clock_us);
  ~VehicleNode();
  const MujocoPlant* plant() const { return plant_.get(); }  // nullptr with the kinematic plant alone

  int64_t last_tick() const { return ticks_.last_tick(); }  // tick of the last VEHICLE_STATE (0: none)
  int64_t published() const { return published_; }          // VEHICLE_STATE messages sent
  double max_slip() const { return max_slip_; }             // largest slip of any foot so far [m]
  int64_t silent_leg_ticks() const { return silent_; }      // leg-ticks stepped without a state
  int64_t late_messages() const { return late_; }           // valid leg states / commands for a tick already done
  int64_t resets() const { return resets_; }
  const std::optional<VehicleSnapshot>& last() const { return last_; }
  // The rigid-fit pose (docs/vehicle.md "The rigid-fit pose"), published on VEHICLE_FIT after each VEHICLE_STATE:
  // the last snapshot, and the largest differences from the supervisor's pose and strain so far, over fitted ticks
  // only, and the ticks whose pose could not be fitted (fewer than 3 feet not on one line).
  const std::optional<RigidFitSnapshot>& last_fit() const { return last_fit_; }
  double max_fit_position_error() const { return max_fit_position_error_; }  // [m]
  double max_fit_rotation_error() const { return max_fit_rotation_error_; }  // [rad]
  double max_strain() const { return max_strain_; }                          // [m]
  int64_t unfitted_ticks() const { return unfitted_ticks_; }
  const VehicleModel& model() const { return model_; }
  const MessageCounters& counters() const { return counters_; }

  // The leg bus (docs/legbus.md "The actuator side"), optional: the actuator board of `leg` on `bus` (not owned).
  // With boards attached the plant moves on the boards' joint positions (the latched, quantised setpoints as the
  // servo reached them) instead of LEG_STATE's joints, and each board's load frame carries that foot's static
  // share of the weight (core/foot_load.hpp).
  void attach_bus(int leg, legbus::Bus* bus, const legbus::ActuatorBoardConfig& config);
  void service_bus();                // frames that arrived: to the boards; their answers onto the bus
  void service_bus(int leg);         // ... to the board of `leg` only (its endpoint had an arrival)
  void bus_advance(int64_t now_us);  // the boards' heartbeats due by `now_us`
  // A tick starts (asv_vehicle: LEG_COMMAND k arrived): the CAN faults waiting are carried out, then bus_advance().
  void begin_tick(int64_t now_us);
  legbus::ActuatorBoard* board(int leg) { return boards_[leg - 1] ? &boards_[leg - 1]->board : nullptr; }
  // The leg bus's faults (CAN_FAULT_INJECT, or asv_sim directly): carried out on the boards at the next
  // bus_advance(), so that a fault starts with a tick and its duration counts from there; a babble floods the bus
  // of that leg's board from then on (legbus::Babbler). False, with the reason, when the request is refused.
  bool inject_can_fault(const can_fault_inject_t& m, std::string* why = nullptr);
  const legbus::Babbler* babbler(int leg) const { return boards_[leg - 1] ? &boards_[leg - 1]->babbler : nullptr; }
  int64_t can_faults_applied() const { return can_faults_applied_; }

  // Ticks a leg state or command may be ahead of the last VEHICLE_STATE, and how many ticks may
  // wait at once (bounds the memory a hostile sender can make the node use).
  static constexpr int64_t kMaxAhead = 1000;
  static constexpr std::size_t kMaxPending = 256;

 private:
  // The ticks: BODY_STATE k (the head), the joint setpoints of LEG_STATE_n k (the parts) and LEG_COMMAND
  // k's reset flag (the side record); released at the head (asv/tick_assembler.hpp).
  struct Setpoint {
    JointValues q;
    SubPhase sub_phase;  // what the leg reports (the rigid fit uses only feet in support)
  };
  using Ticks = TickAssembler<body_state_t, Setpoint, kNumLegs, bool>;
  void count(TickAdmit a);
  void on_command(const leg_command_t& m);
  void on_leg(const leg_state_t& m, int channel_leg);
  void on_body(const body_state_t& b);
  void on_tick(const Ticks::Tick& t);
  void set_board_loads(const VehicleSnapshot& s, const Pose& pose, int64_t tick);
  bool apply_dynamics_loads(int64_t tick);  // vehicle_dynamics_loads.cpp: false without DYNAMICS of `tick`
  std::optional<dynamics_t> dynamics_;      // the newest DYNAMICS (opt_.dynamics_loads)
  void step_fit(const VehicleSnapshot& s, const Pose& pose, bool reset, const body_state_t& b);
  void on_can_fault(const can_fault_inject_t& m);
  void apply_can_faults(int64_t now_us);

  TransportRef lcm_;  // the transport (transport.hpp)
  VehicleNodeOptions opt_;
  Clock clock_;
  MessageCounters counters_;
  Subscriptions subs_;
  std::unique_ptr<CommandGate> auth_;  // with a command key: CAN_FAULT_INJECT signed only
  VehicleModel model_;
  Ticks ticks_;
  std::optional<Pose> last_pose_;
  int64_t last_head_utime_ = -1;
  double dt_ = 0.0;             // the run's tick, from the first BODY_STATE taken
  EventBudget refusal_events_;  // refused CAN fault injections: rate-limited EVENTs  // utime of the newest BODY_STATE
                                // taken (a fresh run's tick 1 is newer)
  std::optional<VehicleSnapshot> last_;
  RigidFitPose fit_;
  std::optional<RigidFitSnapshot> last_fit_;
  PerLeg<std::optional<SubPhase>> sub_phase_{};  // the last sub-phase each leg reported (a silent leg: its last)
  double max_fit_position_error_ = 0.0, max_fit_rotation_error_ = 0.0, max_strain_ = 0.0;
  int64_t unfitted_ticks_ = 0;
  int64_t published_ = 0, silent_ = 0, late_ = 0, resets_ = 0;
  double max_slip_ = 0.0;
  struct Board {
    legbus::Bus* bus;
    legbus::ActuatorBoard board;
    legbus::ActuatorBoardConfig config;  // its tick and its bus's bitrate
    legbus::Babbler babbler;             // the babbling node of can-babble, on this board's bus
  };
  std::array<std::unique_ptr<Board>, kNumLegs> boards_;
  bool on_bus_ = false;  // a board is attached: the plant moves on the boards' joints
  std::vector<legbus::Delivery> arrived_;
  std::vector<legbus::CanFrame> out_;
  std::vector<can_fault_inject_t> can_faults_;  // waiting for the next bus_advance()
  int64_t can_faults_applied_ = 0;
  bool tick_start_ = false;             // inside begin_tick()
  std::unique_ptr<MujocoPlant> plant_;  // --plant mujoco
};

// VEHICLE_STATE of tick `tick` from a snapshot.
vehicle_state_t make_vehicle_state(const VehicleSnapshot& s, int64_t tick, double t, int64_t utime);
// VEHICLE_FIT of tick `tick` from a rigid-fit snapshot.
vehicle_fit_t make_vehicle_fit(const RigidFitSnapshot& s, int64_t tick, double t, int64_t utime);

}  // namespace asv
