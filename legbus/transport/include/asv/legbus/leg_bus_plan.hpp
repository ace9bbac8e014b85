// The leg buses of a process set (docs/legbus-transports.md "Topologies"): every process on the bus (the leg
// controllers, the vehicle's actuator boards, the supervisor's ESTOP, the recorder's frame log, the arbiters)
// takes the same three options and derives the same buses from them, in one place:
//   --leg-bus SPEC              the first bus (udp:GROUP:PORT[?...], socketcan:IFACE; inproc in asv_sim)
//   --leg-bus-topology T        shared: that one bus for the six legs; per-leg: six buses, leg n's on PORT + n - 1
//                               (its arbiter, if any, on ARBITER + n - 1; socketcan: vcan0 -> vcan0 .. vcan5)
//   --leg-bus-bitrate R         500k or 1M (the timing model's and the arbiters' bitrate)
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "asv/cli.hpp"
#include "asv/legbus/bus.hpp"
#include "asv/legbus/bus_spec.hpp"
#include "asv/legbus/timing.hpp"

namespace asv::legbus {

struct LegBusOptions {
  std::string spec;  // "" = no leg bus
  std::string topology = "shared";
  std::string bitrate = "1M";
  bool on() const { return !spec.empty(); }
};

// Adds --leg-bus, --leg-bus-topology and --leg-bus-bitrate to a program's command line.
void add_leg_bus_options(CLI::App& app, LegBusOptions& options);

// The bus of a leg in a topology (index into the buses: 0 shared, leg - 1 per-leg) and the name of bus i
// ("shared", "leg1" .. "leg6": the names of ./asv can --bus, of CAN_FRAME records and of the simulator's report).
inline std::size_t bus_of(timing::Topology t, int leg) {
  return t == timing::Topology::kShared ? 0 : static_cast<std::size_t>(leg - 1);
}
inline std::string bus_name(timing::Topology t, std::size_t i) {
  return t == timing::Topology::kShared ? std::string("shared") : "leg" + std::to_string(i + 1);
}

struct LegBusPlan {
  timing::Topology topology = timing::Topology::kShared;
  double bitrate = 1e6;
  std::vector<BusSpec> buses;  // one (shared) or six (per-leg, leg n's at index n - 1)
  std::size_t bus_of(int leg) const { return legbus::bus_of(topology, leg); }
  std::string name(std::size_t i) const { return bus_name(topology, i); }
};

// The buses the options name. Throws BusSpecError naming the option and value at fault and what is accepted
// (an unknown topology or bitrate, a malformed spec, per-leg ports past 65535).
LegBusPlan plan_leg_buses(const LegBusOptions& options);

// A process's endpoints on the plan's buses (udp, socketcan; inproc is the simulator's).
struct OpenedLegBuses {
  LegBusPlan plan;
  std::vector<std::unique_ptr<Bus>> endpoints;  // one per requested bus index, in the order asked
  std::vector<std::size_t> bus;                 // the plan's bus index of each endpoint
};

// Which buses a process opens: every bus of the plan once (the supervisor, the recorder), one endpoint per leg on
// that leg's bus (the vehicle's six boards: six CAN controllers on a shared cable), or only one leg's bus.
enum class Endpoints { kEachBus, kEachLeg, kOneLeg };

// Plans the options and opens the endpoints, logging each bus as "<name>: <label> NAME: SPEC" once. On failure
// logs why (naming the option and value) and returns the exit status: 2 for bad options or an inproc spec, 1 for
// a bus that cannot be opened; 0 on success.
int open_leg_buses(const LegBusOptions& options, Endpoints which, int leg, const std::string& name,
                   const std::string& label, OpenedLegBuses& out);

}  // namespace asv::legbus
