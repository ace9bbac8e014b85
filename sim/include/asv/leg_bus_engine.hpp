// asv_sim's leg bus (docs/legbus.md "In the simulator"): the inproc buses (one shared, or one per leg) on the
// engine's dispatcher, the leg controllers' and the actuator boards' endpoints on them, and each bus's SYNC
// producer (the arbiter's node). Per tick: begin_tick() at the tick's start (the buses' clocks, heartbeats, the
// SYNC producers' new tick), settle() once the tick's LEG_COMMAND has been handled (every frame transmitted in
// arbitration order and dispatched, SYNC when the awaited setpoints are on the bus or, failing that, when the
// bus is idle, then the end of the legs' wait for feedback). A tick's frames end by the tick's end: what
// arbitration has not put on the wire by then (a babbling node's flood) waits for the next tick, and feedback
// that comes later misses its tick (docs/legbus.md "Faults"). The supervisor hears every bus and
// may send the ESTOP on it; with a log, the recorder logs every frame delivered (CAN_FRAME, simulated delivery time).
#pragma once

#include <array>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "asv/leg_node.hpp"
#include "asv/legbus/inproc_bus.hpp"
#include "asv/legbus/leg_bus_plan.hpp"
#include "asv/legbus/sync_master.hpp"
#include "asv/legbus/timing.hpp"
#include "asv/recorder_node.hpp"
#include "asv/supervisor_node.hpp"
#include "asv/transport.hpp"
#include "asv/vehicle_node.hpp"

namespace asv {

struct SimLegBusOptions {
  legbus::timing::Topology topology = legbus::timing::Topology::kShared;
  double bitrate = 1e6;
  double dt = 0.01;
};

class SimLegBus {
 public:
  SimLegBus(const SimLegBusOptions& options, InprocTransport& dispatcher);
  ~SimLegBus();
  void attach_vehicle(VehicleNode& vehicle);
  void attach_leg(LegNode& leg);  // again after a restart (a fresh endpoint)
  void detach_leg(int leg);       // a killed controller
  // The supervisor's endpoint on every bus (docs/legbus.md "ESTOP"): it hears each frame as it is delivered.
  void attach_supervisor(SupervisorNode& supervisor);
  // The recorder's frame log (docs/legbus.md "The frame log"): every frame delivered on a bus goes into its log
  // with the simulated delivery time.
  void attach_recorder(RecorderNode& recorder);
  // Another node's endpoint on bus `bus` (a tool or a test's node of its own).
  std::unique_ptr<legbus::InprocEndpoint> attach(std::size_t bus, const std::string& name) {
    return buses_[bus]->attach(name);
  }
  // Power-up, before the first tick: the boards' boot-up messages reach the controllers, which then start their
  // nodes (NMT) before their first setpoint.
  void power_up(const std::function<int()>& drain);
  // The start of tick k (its start time t0_us [us]): clocks, heartbeats, SYNC producers.
  void begin_tick(int64_t k, int64_t t0_us, const std::vector<LegNode*>& legs);
  // After the tick's LEG_COMMAND was handled: runs the buses and the dispatcher (`drain`) until nothing moves.
  void settle(const std::function<int()>& drain, const std::vector<LegNode*>& legs);

  std::size_t buses() const { return buses_.size(); }
  const legbus::InprocBus& bus(std::size_t i) const { return *buses_[i]; }
  std::string bus_name(std::size_t i) const { return legbus::bus_name(opt_.topology, i); }
  uint64_t flushed_syncs() const;             // SYNCs sent without every awaited setpoint (a silent controller)
  std::string summary(double seconds) const;  // frames, load and latencies per bus (asv_sim's report)
  // A span of simulated time [from, to) s whose deliveries summary() reports apart, per frame: their number and
  // mean latency against the rest of the run (a babbling node's effect on latency).
  void watch(double from, double to, const std::string& label);

 private:
  std::size_t bus_of(int leg) const { return legbus::bus_of(opt_.topology, leg); }
  bool run_buses(double limit);  // true if any frame moved
  using Stats = std::map<std::pair<bool, uint32_t>, legbus::InprocBus::FrameStats>;
  struct Window {
    std::string label;
    double from, to;
    bool started = false, done = false;
    std::vector<Stats> before, after;  // per bus
  };
  std::vector<Window> windows_;
  double tick_end_ = std::numeric_limits<double>::infinity();  // [s] the end of the current tick
  SimLegBusOptions opt_;
  std::vector<std::unique_ptr<legbus::InprocBus>> buses_;
  std::vector<std::unique_ptr<legbus::InprocEndpoint>> sync_ends_;
  std::vector<std::unique_ptr<legbus::SyncMaster>> syncs_;
  std::array<std::unique_ptr<legbus::InprocEndpoint>, kNumLegs> board_ends_, leg_ends_;
  std::vector<std::unique_ptr<legbus::InprocEndpoint>> supervisor_ends_, recorder_ends_;
  std::vector<legbus::Delivery> logged_;
  VehicleNode* vehicle_ = nullptr;
};

}  // namespace asv
