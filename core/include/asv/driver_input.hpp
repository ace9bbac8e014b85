// The operator's command as the walking stack sees it (driver.c), independent of its transport
// (LCM driver_command_t, a scenario file, a test). Pure: no I/O.
#pragma once

#include <cstdint>
#include <string>

#include "asv/types.hpp"

namespace asv {

struct DriverInput {
  enum class Kind : int8_t { Motion, Stop, Reset };
  Kind kind = Kind::Motion;
  Gait gait = Gait::Wave;         // Motion: the gait its rates are for; Reset: the gait to start in
  double vx = 0, vy = 0, wz = 0;  // wave: body rates [m/s, m/s, rad/s]
  double speed = 0, heading = 0;  // FTL: steering-point speed [m/s] and heading [rad, + left]
};

const char* to_string(DriverInput::Kind k);  // "motion", "stop", "reset"

// Every number of the input is finite (all five, whatever the kind).
bool is_finite(const DriverInput& in);

struct ClampResult {
  DriverInput input;
  bool clamped = false;
  std::string reason;  // empty when nothing was clamped; else one clause per field, joined by "; "
};

// The slide-bar / joystick ranges of driver.c (constants.hpp):
//   wave gait: vx +-2.0 m/s, vy +-1.0 m/s, wz +-1.0 rad/s; FTL: speed 0..1.0 m/s, heading +-0.375 rad.
// Only the fields the input uses are clamped: for Motion the rates of its gait (vx, vy, wz for wave,
// speed and heading for FTL); Stop and Reset carry no rates and are returned unchanged. Fields of the
// other gait are passed through untouched. Precondition: is_finite(in); non-finite values pass through
// unchanged and unreported (reject them before, with is_finite).
// reason names each clamped field with its value and the range, e.g.
//   "vx 2.5 m/s clamped to 2 (range -2..2 m/s)".
ClampResult clamp_to_driver_ranges(const DriverInput& in);

}  // namespace asv
