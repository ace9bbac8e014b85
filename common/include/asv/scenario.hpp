// Scenario files: a gait, a tick, a duration, options and a timed list of driver commands (JSON).
// The format, every key and every error message are described in docs/scenarios.md.
// Everything is checked when the file is loaded, before anything runs: a bad file throws ScenarioError
// with "FILE[:LINE[:COLUMN]]: FIELD: what is wrong; what is accepted".
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "asv/constants.hpp"
#include "asv/driver_input.hpp"
#include "asv/foot_trajectory.hpp"
#include "asv/fault_kinds.hpp"
#include "asv/placing_sequence.hpp"
#include "asv/rangefinder.hpp"
#include "asv/terrain.hpp"
#include "asv/types.hpp"
#include "asv/zmp_limit.hpp"

namespace asv {

struct ScenarioCommand {
  double t;           // time at which the command becomes active [s]
  DriverInput input;  // not clamped: the supervisor clamps to the driver ranges at run time (with an EVENT)
  int index;          // position in "commands" (0-based)
};

// A fault the scenario injects (docs/fault_tolerance.md): at time t, before tick round(t/dt)+1.
struct ScenarioFault {
  using Kind = FaultKind;  // the fault vocabulary: asv/fault_kinds.hpp
  double t = 0.0;
  Kind kind = Kind::Kill;
  int leg = 0;                    // 1..6 (0 for the supervisor)
  double delay_s = 0.0;           // Delay
  double fraction = 0.0;          // Drop, 0..1
  int64_t seed = 1;               // Drop, CanCorrupt
  int joint = 0;                  // CanStuck: 0 = d1, 1 = d2, 2 = theta
  int can_id = kDefaultBabbleId;  // CanBabble: the 11-bit identifier it floods
  double duration = 0.0;          // the CAN kinds [s]: 0 = until can-clear (CanBusOff: the time off the bus)
  int index = 0;                  // position in "faults"
};
const char* to_string(ScenarioFault::Kind k);  // fault_kind_name

// The FTL steering law (SteeringLaw, asv/types.hpp): centroid (steering.c, eq. 3.4) or minmax.

// The CAN leg bus (docs/legbus.md), scenario key "leg_bus": {"topology": "shared"|"per-leg", "bitrate": "1M"|"500k"}.
// A scenario with the key runs with the bus (inproc in ./asv sim, udp in ./asv up); the command line's
// --leg-bus-topology / --leg-bus-bitrate, when given, win over the file.
struct ScenarioLegBus {
  bool on = false;
  std::string topology = "shared";
  std::string bitrate = "1M";
};

// The terrain (docs/terrain.md), scenario key "terrain": {"kind": ..., its parameters, "rangefinder": {...}}.
// Without the key no terrain code runs: the ground is support.c's level z = 0 and every trace stays as it was.
struct ScenarioTerrain {
  TerrainSpec spec;               // the true terrain (the heightfield's samples loaded)
  RangefinderConfig rangefinder;  // the cab's scanner (its seed, range_sigma and period from the file)
  std::string file_sha256;        // heightfield: the SHA-256 of its file
};

struct Scenario {
  std::string path, name, description;  // name defaults to the file's stem when the file has none
  Gait gait = Gait::Wave;               // the gait at t = 0
  double dt = thesis::kDeltaTime, duration = 0.0;
  WorkingVolumeMode working_volume = WorkingVolumeMode::Constrained;
  double min_period = thesis::kDefaultMinPeriod;
  DecelFactors decel_factors = DecelFactors::Listing;
  PeriodLaw period_law = PeriodLaw::Listing;
  // FTL steering (in options_json() only when not centroid, so that run metadata stay as they were)
  SteeringLaw steering_law = SteeringLaw::Centroid;
  // FTL: eq. 3.4's centroid (in options_json() only when not footholds)
  SteeringCentroid steering_centroid = SteeringCentroid::Footholds;
  std::vector<ScenarioCommand> commands;       // t rises strictly; commands[0].t == 0
  std::vector<ScenarioFault> faults;           // t non-decreasing
  bool auto_restart = true;                    // a killed leg is restarted (./asv up, ./asv sim)
  double restart_backoff = 0.5;                // ./asv sim: simulated seconds from a kill to the restart
  bool auto_resume = false;                    // walking resumes at once after the recovery
  ScenarioLegBus leg_bus;                      // the leg bus (off unless the file has "leg_bus")
  std::optional<ScenarioTerrain> terrain;      // "terrain" (docs/terrain.md); nullopt: level ground, no terrain model
  CreepGait creep;                             // "sequence", "placing_offset": the creep gait (docs/creep.md)
  SwingProfile swing = SwingProfile::Listing;  // "swing_profile" (asv/foot_trajectory.hpp; docs/dynamics.md)
  bool dynamics = false;                       // "dynamics": the supervisor's dynamics estimate (docs/dynamics.md)
  std::string sha256;                          // hex SHA-256 of the file's bytes (OpenSSL EVP)

  ZmpLaw zmp;  // "decel_law", "stability", "zmp_margin_min" (asv/zmp_limit.hpp; docs/dynamics.md)

  int64_t ticks() const;  // llround(duration / dt)

  // The command active in tick k (k = 1..ticks): the last one with t <= (k-1)*dt + 1e-9.
  // k < 1 is treated as 1. Commands with t >= duration are legal and simply never become active.
  const ScenarioCommand& active_command(int64_t k) const;

  // Every option with its effective value, plus the file's identity (for the trace's .csv.json):
  // scenario (path), sha256, name, description, gait, dt, duration, ticks, working_volume, min_period,
  // decel_factors, period_law, command_count, faults, auto_restart, restart_backoff, auto_resume; leg_bus only when
  // the file has it (the metadata of a scenario without it stay as they were).
  nlohmann::json options_json() const;
};

struct ScenarioError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Reads the file (binary) and parses it; throws ScenarioError (also when the file cannot be read).
Scenario load_scenario(const std::string& path);
// Parses text as the content of the file `path` (path is used in messages and in Scenario::path).
Scenario parse_scenario(const std::string& text, const std::string& path);

// Lower-case hex SHA-256 of bytes (OpenSSL EVP).
std::string sha256_hex(const std::string& bytes);

}  // namespace asv
