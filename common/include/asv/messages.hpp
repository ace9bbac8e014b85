// Conversions between the pure library's values and the LCM message types (lcmtypes/).
// One place, so every node and tool encodes a value the same way.
#pragma once

#include <optional>
#include <string>

#include "asv/body_state_t.hpp"
#include "asv/driver_command_t.hpp"
#include "asv/driver_input.hpp"
#include "asv/event_t.hpp"
#include "asv/fault_detector.hpp"
#include "asv/leg_command_t.hpp"
#include "asv/leg_state_t.hpp"
#include "asv/tick_ack_t.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {

int8_t to_lcm(Gait g);
std::optional<Gait> gait_from_lcm(int8_t g);
int8_t to_lcm(WorkingVolumeMode m);
std::optional<WorkingVolumeMode> working_volume_from_lcm(int8_t m);

// LEG_COMMAND for one tick; `echo` is what the supervisor knows of every leg.
leg_command_t make_leg_command(const SupervisorTick& tick, const WalkSupervisor& sup, int64_t utime);
// One leg's part of it (leg 1..6). nullopt with `why` when the command is unusable (bad enum,
// non-finite numbers).
std::optional<LegTickCommand> leg_tick_command(const leg_command_t& msg, int leg, double dt, std::string* why);

// LEG_STATE_n
leg_state_t make_leg_state(int leg, const LegTickResult& r, int64_t tick, double t, int8_t mode, int64_t utime);
// A lockstep tick that went on without some leg's state (a faulty leg, or a missed state): a tick
// assembler (recorder, display) takes that leg's newest state instead of waiting for it.
bool tick_without_some_leg(const body_state_t& b);

// The values of a leg state as the fault detector checks them (check_leg_state in
// fault_detector.hpp is the one check of a leg state); no check here.
LegStateSample leg_state_sample(const leg_state_t& msg);

// DRIVER_COMMAND -> DriverInput (no clamping here). nullopt with `why` for non-finite values or a
// bad gait code.
std::optional<DriverInput> driver_input_from(const driver_command_t& msg, std::string* why);

event_t make_event(int8_t severity, int16_t kind, int8_t leg, const std::string& process, int64_t tick, double t,
                   const std::string& text, int64_t utime);

// TICK_ACK of a lockstep participant (`node`: its process name) for `tick`.
tick_ack_t make_tick_ack(int64_t tick, const std::string& node, int64_t utime);

}  // namespace asv
