// asv_sim SCENARIO.json [--trace OUT.csv] [--log OUT.lcmlog] [--quiet] [--stats] [fault options]
// Runs the supervisor, six leg controllers, the terrain model, the recorder and the vehicle in one
// process, in lockstep, over the in-process dispatcher (asv/transport.hpp; --engine memq: LCM's
// memq://, same delivery order): the same scenario always gives the same trace, byte for byte.
// Exit status: 0 success, 1 failure at run time, 2 bad input or usage, 130 after Ctrl-C.
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <optional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "asv/cli.hpp"
#include "asv/leg_node.hpp"
#include "asv/law_options.hpp"
#include "asv/zmp_options.hpp"
#include "asv/metrics_sink.hpp"
#include "asv/recorder_node.hpp"
#include "asv/run_metadata.hpp"
#include "asv/scenario.hpp"
#include "asv/supervisor_node.hpp"
#include "asv/terrain_node.hpp"
#include "asv/vehicle_node.hpp"
#include "asv/ground_contact.hpp"
#include "asv/foothold_stats.hpp"
#include "asv/leg_bus_engine.hpp"
#include "asv/sim_supervisor_restart.hpp"
#include "asv/can_fault_inject_t.hpp"
#include "asv/event_t.hpp"
#include "asv/fault_inject_t.hpp"
#include "asv/messages.hpp"
#include "asv/process.hpp"
#include "asv/transport.hpp"
#include "asv/version.hpp"

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
void on_signal(int) { g_interrupted = 1; }

double seconds_since(const std::chrono::steady_clock::time_point& t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct SimOptions {
  std::string scenario_path, trace_path, log_path, metrics_path;
  bool quiet = false, stats = false, metrics_stop = false;
  std::string engine = "inproc";
  asv::FaultOptions fault;
  std::string leg_bus;  // "" = off; "inproc"
  std::string leg_bus_topology = "shared", leg_bus_bitrate = "1M";
  std::string plant = "kinematic", plant_model = asv::default_plant_model();  // docs/dynamics.md
  asv::LawOptions laws;                                                       // --period-law, --steering-law
  asv::ZmpOptions zmp;    // --decel-law, --stability, --zmp-margin-min (docs/dynamics.md)
  bool dynamics = false;  // --dynamics: DYNAMICS and the trace's dyn group (docs/dynamics.md)
  std::string swing;      // --swing-profile: "" = the scenario's (docs/dynamics.md "A smooth swing")
};

// Messages published on each channel during the run (--stats): channel -> (messages, bytes).
using ChannelStats = std::map<std::string, std::pair<int64_t, int64_t>>;

void print_stats(const ChannelStats& stats) {
  int64_t messages = 0, bytes = 0;
  std::printf("  messages per channel:\n");
  for (const auto& [channel, c] : stats) {
    std::printf("    %-16s %10lld messages %12lld bytes\n", channel.c_str(), static_cast<long long>(c.first),
                static_cast<long long>(c.second));
    messages += c.first, bytes += c.second;
  }
  std::printf("    %-16s %10lld messages %12lld bytes\n", "total", static_cast<long long>(messages),
              static_cast<long long>(bytes));
}

// With a terrain, the metrics file (--metrics) also gets "terrain": the legs' footholds (FootholdStats::json) and the
// plant's largest foot slip [m] (the footholds experiment reads them: docs/terrain.md "The footholds experiment").
bool add_terrain_metrics(const std::string& path, const asv::FootholdStats& footholds, double max_slip) {
  nlohmann::json j;
  {
    std::ifstream in(path);
    j = nlohmann::json::parse(in, nullptr, false);
  }
  if (j.is_discarded()) return std::fprintf(stderr, "asv_sim: %s: cannot read the metrics back\n", path.c_str()), false;
  j["terrain"] = {{"footholds", nlohmann::json::parse(footholds.json())}, {"max_slip_m", max_slip}};
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (f) f << j.dump() << "\n";
  if (!f) return std::fprintf(stderr, "asv_sim: %s: cannot write the metrics\n", path.c_str()), false;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "ASV simulator: every node in one process, in lockstep (deterministic), including the "
      "scenario's faults (docs/fault_tolerance.md): a tick ends when nothing more can arrive.",
      "asv_sim"};
  SimOptions o;
  app.add_option("scenario", o.scenario_path, "the scenario file (JSON, docs/scenarios.md)")
      ->required()
      ->type_name("SCENARIO.json");
  app.add_option("--trace", o.trace_path, "write the trace CSV to F (and the run's metadata to F.json)")
      ->type_name("F");
  app.add_option("--log", o.log_path,
                 "write a lossless LCM event log of every message to F (with --leg-bus also every bus frame, channel "
                 "CAN_FRAME)")
      ->type_name("F");
  app.add_flag("--quiet", o.quiet, "no progress lines");
  app.add_option("--metrics", o.metrics_path, "write the run's experiment figures to F (JSON, docs/reproduction.md)")
      ->type_name("F");
  app.add_flag("--metrics-stop", o.metrics_stop, "with --metrics: end the run once its outcome is decided");
  app.add_flag("--stats", o.stats, "print the messages published on each channel at the end");
  app.add_option("--engine", o.engine,
                 "inproc: the in-process dispatcher; memq: LCM's memq:// (the engine of earlier versions, same "
                 "delivery order, for comparison)")
      ->check(CLI::IsMember({"inproc", "memq"}))
      ->capture_default_str();
  CLI::Option* leg_bus_opt =
      app.add_option("--leg-bus", o.leg_bus,
                     "run the CAN leg bus between the leg controllers and the actuator boards (docs/legbus.md); the "
                     "simulator's bus is inproc (deterministic, in simulated time)")
          ->type_name("[inproc]")
          ->expected(0, 1);
  CLI::Option* topology_opt =
      app.add_option("--leg-bus-topology", o.leg_bus_topology,
                     "shared: one bus for the six legs; per-leg: one each (default: the scenario's \"leg_bus\", else "
                     "shared)");
  CLI::Option* bitrate_opt = app.add_option("--leg-bus-bitrate", o.leg_bus_bitrate,
                                            "the bus's bitrate: 500k or 1M (default: the scenario's, else 1M)");
  app.add_option("--plant", o.plant,
                 "kinematic: the kinematic plant alone; mujoco: also the physical plant (PLANT_STATE, the trace's "
                 "plant group; docs/dynamics.md)")
      ->check(CLI::IsMember({"kinematic", "mujoco"}))
      ->capture_default_str();
  app.add_option("--plant-model", o.plant_model, "with --plant mujoco: the model file (MJCF, models/generate.py)")
      ->capture_default_str();
  app.add_option("--swing-profile", o.swing,
                 "the path of a foot in the air: listing or smooth (default: the scenario's \"swing_profile\", else "
                 "listing; smooth is for level ground; docs/dynamics.md \"A smooth swing\")")
      ->check(CLI::IsMember({"listing", "smooth"}));
  asv::add_fault_options(app, o.fault);
  asv::add_law_options(app, o.laws);
  asv::add_zmp_options(app, o.zmp);
  app.add_flag("--dynamics", o.dynamics,
               "the supervisor's dynamics estimate: DYNAMICS, the trace's dyn group, the summary's dynamics figures "
               "(docs/dynamics.md; also the scenario key \"dynamics\": true)");
  asv::add_version_flag(app);
  if (int rc = asv::parse_command_line(app, argc, argv); rc >= 0) return rc;
  const std::string &scenario_path = o.scenario_path, &trace_path = o.trace_path, &log_path = o.log_path;
  const bool quiet = o.quiet;
  const int miss_limit = o.fault.miss_limit;

  asv::Scenario sc;
  try {
    sc = asv::load_scenario(scenario_path);
  } catch (const asv::ScenarioError& e) {
    std::fprintf(stderr, "asv_sim: %s\n", e.what());
    return 2;
  }
  asv::apply_law_options(o.laws, sc.period_law, sc.steering_law);
  asv::apply_centroid_option(o.laws, sc.steering_centroid);
  asv::apply_zmp_options(o.zmp, sc.zmp);
  sc.dynamics = sc.dynamics || o.dynamics;  // docs/dynamics.md
  if (!o.swing.empty()) sc.swing = o.swing == "smooth" ? asv::SwingProfile::Smooth : asv::SwingProfile::Listing;
  if (sc.terrain && sc.swing != asv::SwingProfile::Listing) {
    std::fprintf(stderr, "asv_sim: --swing-profile smooth is for level ground; %s has a terrain (docs/dynamics.md)\n",
                 scenario_path.c_str());
    return 2;
  }
  if (int rc = asv::check_supervisor_kills(sc, leg_bus_opt->count() > 0 || sc.leg_bus.on); rc != 0) return rc;

  // the leg bus: --leg-bus or the scenario's "leg_bus" (the command line's topology and bitrate win); only inproc in
  // the simulator; the configuration must pass the timing check
  const bool leg_bus = leg_bus_opt->count() > 0 || sc.leg_bus.on;
  for (const asv::ScenarioFault& f : sc.faults)
    if (asv::fault_kind_info(f.kind).leg_bus && !leg_bus) {
      std::fprintf(stderr,
                   "asv_sim: %s: faults[%d]: %s acts on the leg bus, which this run does not have; run it with "
                   "--leg-bus or the scenario key \"leg_bus\" (docs/legbus.md \"Faults\")\n",
                   sc.path.c_str(), f.index, asv::to_string(f.kind));
      return 2;
    }
  asv::legbus::timing::Config bus_cfg;
  if (leg_bus) {
    if (sc.leg_bus.on && topology_opt->count() == 0) o.leg_bus_topology = sc.leg_bus.topology;
    if (sc.leg_bus.on && bitrate_opt->count() == 0) o.leg_bus_bitrate = sc.leg_bus.bitrate;
    std::string err;
    if (!o.leg_bus.empty() && o.leg_bus != "inproc") {
      std::fprintf(stderr,
                   "asv_sim: --leg-bus %s: the simulator's leg bus is inproc (deterministic, in simulated time); "
                   "udp and socketcan buses are for ./asv up\n",
                   o.leg_bus.c_str());
      return 2;
    }
    if (o.engine != "inproc") {
      std::fprintf(stderr, "asv_sim: --leg-bus needs --engine inproc (the bus runs on the in-process dispatcher)\n");
      return 2;
    }
    if (!asv::legbus::timing::parse_topology(o.leg_bus_topology, bus_cfg.topology, err) ||
        !asv::legbus::timing::parse_bitrate(o.leg_bus_bitrate, bus_cfg.bitrate, err)) {
      std::fprintf(stderr, "asv_sim: %s\n", err.c_str());
      return 2;
    }
    bus_cfg.tick_rate = 1.0 / sc.dt;
    const auto report = asv::legbus::timing::analyse(bus_cfg);
    if (!report.accepted) {
      std::fprintf(stderr, "asv_sim: the leg bus is refused: %s\n%s", report.refusal.c_str(),
                   asv::legbus::timing::format_table(report).c_str());
      return 2;
    }
  }

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const auto t0 = std::chrono::steady_clock::now();

  // The engine: the in-process dispatcher, or LCM's memq:// (docs/architecture.md "Transports")
  std::unique_ptr<lcm::LCM> memq;
  std::unique_ptr<asv::Transport> transport;
  asv::InprocTransport* inproc = nullptr;
  if (o.engine == "memq") {
    memq = std::make_unique<lcm::LCM>("memq://");
    if (!memq->good()) {
      std::fprintf(stderr, "asv_sim: cannot create the in-process LCM (memq://)\n");
      return 1;
    }
    transport = std::make_unique<asv::LcmTransport>(*memq);
  } else {
    transport = std::make_unique<asv::InprocTransport>();
    inproc = static_cast<asv::InprocTransport*>(transport.get());
  }
  asv::Transport& lcm = *transport;
  ChannelStats stats;
  if (o.stats && memq)  // every message on every channel, counted as it is delivered (before any node)
    memq->subscribeFunction(
        ".*",
        +[](const lcm::ReceiveBuffer* rb, const std::string& channel, ChannelStats* st) {
          auto& c = (*st)[channel];
          ++c.first;
          c.second += rb->data_size;
        },
        &stats);

  // Simulated time [us]: the leg controllers' timers (delays) run on it, and it is the `utime` of
  // every message and the timestamp of every logged event, so a simulated log is the same on every
  // run and plays back at the simulated pace (docs/architecture.md "Transports").
  int64_t sim_now_us = 0;
  auto sim_clock = [&sim_now_us] { return sim_now_us; };
  std::unique_ptr<asv::RecorderNode> recorder;
  try {
    asv::RecorderOptions ro;
    ro.trace_path = trace_path;
    ro.log_path = log_path;
    ro.leg_bus = leg_bus;            // the trace's bus group (docs/trace_format.md)
    ro.plant = o.plant == "mujoco";  // the trace's plant group (docs/trace_format.md)
    ro.law_group = sc.period_law != asv::PeriodLaw::Listing || sc.steering_law != asv::SteeringLaw::Centroid;
    ro.dynamics = sc.dynamics;  // the trace's dyn group (docs/trace_format.md)
    recorder = std::make_unique<asv::RecorderNode>(lcm, ro, sim_clock);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "asv_sim: %s\n", e.what());
    return 2;
  }
  // the true terrain (docs/terrain.md): the vehicle's ground, the rangefinder's target and the map's source
  asv::TerrainNodeOptions terrain_options;
  if (sc.terrain) {
    terrain_options.terrain = std::make_shared<const asv::Terrain>(sc.terrain->spec);
    terrain_options.rangefinder = sc.terrain->rangefinder;
  }
  asv::TerrainNode terrain(lcm, sim_clock, terrain_options);
  std::optional<asv::GroundContactStats> ground_contact;
  std::optional<asv::FootholdStats> footholds;  // the legs' probes and touchdowns (docs/terrain.md)
  if (sc.terrain) ground_contact.emplace(lcm), footholds.emplace(lcm);
  const double dt = sc.dt;
  std::unique_ptr<asv::MetricsSink> metrics;  // --metrics: an observer, like the recorder
  if (!o.metrics_path.empty()) metrics = std::make_unique<asv::MetricsSink>(lcm, asv::metrics_options(sc));
  auto make_leg = [&](int leg) {
    asv::LegNodeOptions lo;
    lo.allow_fault_injection = true;  // faults come from the scenario
    lo.stale_us = 0;                  // no wall-clock staleness in process
    lo.miss_limit = miss_limit;
    lo.terrain = sc.terrain.has_value();  // the map, the contact, footholds on the map (docs/terrain.md)
    lo.swing = sc.swing;                  // the path of a foot in the air (docs/dynamics.md "A smooth swing")
    return std::make_unique<asv::LegNode>(lcm, leg, lo, sim_clock, sim_clock);
  };
  std::vector<std::unique_ptr<asv::LegNode>> legs;
  for (int leg = 1; leg <= asv::kNumLegs; ++leg) legs.push_back(make_leg(leg));

  asv::VehicleNodeOptions vo;
  vo.allow_fault_injection = true;  // the leg bus's faults come from the scenario (CAN_FAULT_INJECT)
  vo.plant = o.plant;               // the physical plant beside it (docs/dynamics.md)
  vo.dynamics_loads = sc.dynamics;  // with the leg bus: the load frames from DYNAMICS (docs/dynamics.md)
  vo.plant_config.model_path = o.plant_model;
  vo.plant_config.dt = sc.dt;
  vo.model.terrain = vo.plant_config.terrain = terrain_options.terrain;  // nullptr: level ground z = 0
  std::unique_ptr<asv::VehicleNode> vehicle_ptr;
  try {
    vehicle_ptr = std::make_unique<asv::VehicleNode>(lcm, vo, sim_clock);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "asv_sim: %s\n", e.what());
    return 2;
  }
  asv::VehicleNode& vehicle = *vehicle_ptr;  // the simulated machine: an observer (no feedback into control)
  asv::SupervisorOptions so = asv::supervisor_options(sc);
  so.ack_nodes = {"recorder", "vehicle"};
  so.external_clock = true;
  so.miss_limit = miss_limit;
  so.auto_resume = so.auto_resume || o.fault.auto_resume;
  so.containment = !o.fault.no_containment;
  // in a slot: a scenario's kill of the supervisor destroys it and a fresh, rebuilding one takes its place
  // (asv/sim_supervisor_restart.hpp)
  std::optional<asv::SupervisorNode> supervisor_slot;
  supervisor_slot.emplace(lcm, so, sim_clock);
  asv::SupervisorNode& supervisor = *supervisor_slot;
  int64_t gap_us = 0;            // simulated time without a supervisor (its restarts): ticks stay k, time goes on
  bool supervisor_lost = false;  // a killed supervisor could not be rebuilt

  // the leg bus (docs/legbus.md "In the simulator")
  std::unique_ptr<asv::SimLegBus> bus;
  auto leg_ptrs = [&legs] {
    std::vector<asv::LegNode*> v;
    for (auto& l : legs) v.push_back(l.get());
    return v;
  };
  if (leg_bus) {
    asv::SimLegBusOptions bo;
    bo.topology = bus_cfg.topology;
    bo.bitrate = bus_cfg.bitrate;
    bo.dt = dt;
    bus = std::make_unique<asv::SimLegBus>(bo, *inproc);
    bus->attach_vehicle(vehicle);
    for (auto& l : legs) bus->attach_leg(*l);
    bus->attach_supervisor(supervisor);                      // it hears the bus and may send the ESTOP
    if (!log_path.empty()) bus->attach_recorder(*recorder);  // the frame log (CAN_FRAME)
  }

  // ---- the scenario's faults, in process (docs/fault_tolerance.md)
  std::size_t next_fault = 0;
  std::vector<std::pair<int64_t, int>> restarts;  // (tick before which it happens, leg)
  auto sim_event = [&](int16_t kind, int leg, int64_t tick, const std::string& text) {
    asv::publish(lcm, "EVENT",
                 asv::make_event(
                     kind == asv::event_t::KIND_PROCESS_RESTARTED ? asv::event_t::SEV_INFO : asv::event_t::SEV_WARNING,
                     kind, static_cast<int8_t>(leg), "sim", tick, tick * dt, text, sim_now_us));
  };
  auto inject = [&](int leg, int8_t kind, const asv::ScenarioFault& f) {
    asv::fault_inject_t m{};
    m.utime = sim_now_us;
    m.seq = f.index + 1;
    m.leg = static_cast<int8_t>(leg);
    m.kind = kind;
    m.delay_s = f.delay_s;
    m.fraction = f.fraction;
    m.seed = f.seed;
    asv::set_text(m.source, "sim");
    asv::publish(lcm, "FAULT_INJECT", m);
  };
  // the leg bus's faults (docs/legbus.md "Faults"): CAN_FAULT_INJECT to the vehicle, which runs the boards; they
  // act from the next tick's start, so tick k is the first on which they are observable
  auto inject_can = [&](const asv::ScenarioFault& f, int64_t k) {
    asv::can_fault_inject_t m{};
    m.utime = sim_now_us;
    m.seq = f.index + 1;
    m.kind = static_cast<int8_t>(asv::fault_kind_info(f.kind).can_inject_kind);
    m.leg = static_cast<int8_t>(f.leg);
    m.joint = static_cast<int8_t>(f.joint);
    m.fraction = f.fraction;
    m.id = f.can_id;
    m.duration_s = f.duration;
    m.seed = f.seed;
    asv::set_text(m.source, "sim");
    asv::publish(lcm, "CAN_FAULT_INJECT", m);
    if (f.kind == asv::ScenarioFault::Kind::CanBabble && bus) {
      char label[96];
      std::snprintf(label, sizeof label, "babble of actuator %d, id 0x%03x, for %.3f s (and 0.1 s after)", f.leg,
                    f.can_id, f.duration);
      bus->watch(k * dt, k * dt + f.duration + 0.1, label);
    }
  };
  auto restart = [&](int leg, int64_t k) {
    if (bus) bus->detach_leg(leg);
    legs[leg - 1] = make_leg(leg);
    if (bus) bus->attach_leg(*legs[leg - 1]);
    sim_event(asv::event_t::KIND_PROCESS_RESTARTED, leg, k, "leg" + std::to_string(leg) + " restarted (a fresh node)");
  };
  // Faults and restarts that act before tick `next` starts (k = round(t/dt) + 1).
  auto apply_faults = [&](int64_t next) {
    using K = asv::ScenarioFault::Kind;
    const int64_t k = next - 1;
    for (auto it = restarts.begin(); it != restarts.end();) {
      if (it->first <= next) {
        if (!legs[it->second - 1]) restart(it->second, k);
        it = restarts.erase(it);
      } else {
        ++it;
      }
    }
    while (next_fault < sc.faults.size() && std::llround(sc.faults[next_fault].t / dt) + 1 <= next) {
      const asv::ScenarioFault& f = sc.faults[next_fault++];
      if (f.kind == K::KillSupervisor) {  // killed, the legs hold, restarted, rebuilt (asv/sim_supervisor_restart.hpp)
        asv::SimSupervisorRestart r{lcm, supervisor_slot,    so, sim_clock, sim_now_us, gap_us,
                                    dt,  sc.restart_backoff, {}};
        for (auto& l : legs) r.legs.push_back(l.get());
        if (!r.run(f, k, [&](int16_t kind, int64_t tick, const std::string& text) { sim_event(kind, 0, tick, text); }))
          supervisor_lost = true;
        continue;
      }
      auto& node = legs[f.leg - 1];
      const std::string what = std::string("faults[") + std::to_string(f.index) + "]: " + asv::to_string(f.kind) +
                               " leg " + std::to_string(f.leg);
      const bool on_bus = asv::fault_kind_info(f.kind).leg_bus;
      if (!node && f.kind != K::Restart && !on_bus) {
        std::fprintf(stderr, "asv_sim: t = %.2f s: %s: leg %d is not running (killed); ignored\n", k * dt, what.c_str(),
                     f.leg);
        continue;
      }
      if (f.kind != K::Restart) sim_event(asv::event_t::KIND_FAULT_INJECTED, f.leg, k, what + " (simulated)");
      switch (f.kind) {
        case K::Kill:
          if (bus) bus->detach_leg(f.leg);
          node.reset();
          sim_event(asv::event_t::KIND_PROCESS_DIED, f.leg, k, "leg" + std::to_string(f.leg) + " killed (simulated)");
          if (sc.auto_restart) restarts.emplace_back(next + std::llround(sc.restart_backoff / dt), f.leg);
          break;
        case K::Freeze:
          node->set_paused(true);
          break;
        case K::Thaw:
          node->set_paused(false);
          break;
        case K::Delay:
        case K::Drop:
        case K::Garble:
        case K::Clear:  // FAULT_INJECT of the vocabulary's kind (asv/fault_kinds.hpp)
          inject(f.leg, static_cast<int8_t>(asv::fault_kind_info(f.kind).inject_kind), f);
          break;
        case K::Restart:
          restart(f.leg, k);
          break;
        case K::KillSupervisor:
          break;  // handled above (asv/sim_supervisor_restart.hpp)
        case K::CanSilence:
        case K::CanStuck:
        case K::CanCorrupt:
        case K::CanStale:
        case K::CanBabble:
        case K::CanBusOff:
        case K::CanClear:
          inject_can(f, k);
          break;
      }
    }
  };

  const int64_t total = sc.ticks();
  auto last_progress = t0;
  int status = 0;
  // every message that can be delivered now; -1 on an LCM error
  auto drain = [&]() -> int { return lcm.dispatch_all(); };
  apply_faults(1);
  terrain.publish_now();
  if (bus) {
    bus->power_up(drain);
    bus->begin_tick(1, 0, leg_ptrs());
  }
  supervisor.start();
  while (!supervisor.finished() && !(o.metrics_stop && metrics && metrics->decided())) {
    if (g_interrupted) {
      status = 130;
      break;
    }
    if (drain() < 0) {
      std::fprintf(stderr, "asv_sim: LCM error while handling messages\n");
      status = 1;
      break;
    }
    if (bus) bus->settle(drain, leg_ptrs());  // setpoints, SYNC, feedback, then the leg states
    const int64_t k = supervisor.tick();
    // the end of tick k: delayed states due before it, then whatever has not come is missed
    sim_now_us = std::llround(k * dt * 1e6) + gap_us - 1;
    for (auto& l : legs)
      if (l) l->poll(sim_now_us);
    drain();
    if (!supervisor.tick_complete()) {
      supervisor.boundary();
      drain();
    }
    if (!supervisor.tick_complete()) {
      std::fprintf(stderr, "asv_sim: tick %lld cannot complete: %s\n", static_cast<long long>(k),
                   supervisor.failed() ? supervisor.failure().c_str()
                                       : ("still waiting for: " + supervisor.waiting_for()).c_str());
      status = 1;
      break;
    }
    apply_faults(k + 1);
    drain();
    if (supervisor_lost) {
      status = 1;
      break;
    }
    sim_now_us = std::llround(k * dt * 1e6) + gap_us;
    if (bus) bus->begin_tick(k + 1, sim_now_us, leg_ptrs());
    supervisor.next_tick();
    const auto now = std::chrono::steady_clock::now();
    if (!quiet && std::chrono::duration<double>(now - last_progress).count() >= 2.0) {
      last_progress = now;
      std::fprintf(stderr, "asv_sim: t = %.2f / %.2f s (%3.0f %%)\n", supervisor.completed() * sc.dt, total * sc.dt,
                   100.0 * supervisor.completed() / std::max<int64_t>(total, 1));
    }
  }
  if (status == 0 && !supervisor.unrecovered().empty()) {
    std::fprintf(stderr, "asv_sim: %s\n", supervisor.unrecovered().c_str());
    status = 1;
  }
  // deliver what is still queued (the last row's acknowledgement, events) to the log
  lcm.dispatch_all();
  const double wall = seconds_since(t0);
  try {
    recorder->close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "asv_sim: %s\n", e.what());
    return 1;
  }

  if (metrics && !asv::write_metrics(*metrics, o.metrics_path)) return 1;
  if (metrics && footholds && !add_terrain_metrics(o.metrics_path, *footholds, vehicle.max_slip())) return 1;
  const asv::RunSummary& s = recorder->summary();
  if (!trace_path.empty()) {
    asv::RunMetadata meta;
    meta.version = asv::git_version();
    meta.program = "asv_sim";
    meta.transport = "memq://";  // the delivery order (LCM memq://), which both engines keep
    meta.clock = "lockstep";
    meta.scenario = sc.options_json();
    meta.options = {{"trace", trace_path},
                    {"log", log_path.empty() ? nlohmann::json(nullptr) : nlohmann::json(log_path)}};
    meta.complete = status == 0;
    meta.summary = nlohmann::json::parse(s.json());
    meta.extra["vehicle"] = {{"max_slip_m", vehicle.max_slip()}, {"silent_leg_ticks", vehicle.silent_leg_ticks()}};
    if (footholds)  // the feet on the terrain: the legs' probes and touchdowns (docs/terrain.md)
      meta.extra["vehicle"]["footholds"] = nlohmann::json::parse(footholds->json());
    if (const asv::MujocoPlant* p = vehicle.plant())
      meta.extra["vehicle"]["plant"] = {{"model", p->config().model_path},
                                        {"substeps", p->substeps()},
                                        {"max_position_error_m", p->max_position_error()},
                                        {"max_attitude_error_rad", p->max_attitude_error()},
                                        {"max_slip_m", p->max_slip()},
                                        {"tipped", p->ever_tipped()}};
    try {
      asv::write_run_metadata(asv::run_metadata_path(trace_path), meta);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "asv_sim: %s\n", e.what());
      return 1;
    }
  }
  std::printf("%s: %s (%s), %s\n", sc.name.c_str(), sc.path.c_str(), asv::to_string(sc.gait),
              status == 130 ? "interrupted"
              : status      ? "FAILED"
                            : "complete");
  std::fputs(s.text(wall).c_str(), stdout);
  std::printf("  vehicle: max foot slip %.3g m, silent leg-ticks %lld\n", vehicle.max_slip(),
              static_cast<long long>(vehicle.silent_leg_ticks()));
  std::printf("  vehicle rigid fit: max pose difference %.3g m, %.3g rad, max strain %.3g m, unfitted ticks %lld\n",
              vehicle.max_fit_position_error(), vehicle.max_fit_rotation_error(), vehicle.max_strain(),
              static_cast<long long>(vehicle.unfitted_ticks()));
  if (sc.terrain)
    std::printf("  %s: %s\n  %s\n  %s\n", asv::to_string(sc.terrain->spec.kind), ground_contact->text().c_str(),
                terrain.summary().c_str(), footholds->text().c_str());
  if (const asv::MujocoPlant* p = vehicle.plant())
    std::printf(
        "  physical plant (MuJoCo, %d steps per tick, %.0f us CPU per tick): pose error up to %.3g m and %.3g "
        "deg, max slip in contact %.3g m, ground load %.2f-%.2f of the weight, %s\n",
        p->substeps(), p->ticks() ? 1e6 * p->step_seconds() / static_cast<double>(p->ticks()) : 0.0,
        p->max_position_error(), p->max_attitude_error() * 57.29577951308232, p->max_slip(), p->min_load_share(),
        p->max_load_share(), p->ever_tipped() ? "TIPPED" : "no tipping");
  if (bus)
    std::printf("  leg bus (inproc, %s, %s): SYNCs without every setpoint %llu\n%s",
                asv::legbus::timing::topology_name(bus_cfg.topology),
                asv::legbus::timing::format_bitrate(bus_cfg.bitrate).c_str(),
                static_cast<unsigned long long>(bus->flushed_syncs()),
                bus->summary(supervisor.completed() * sc.dt).c_str());
  if (bus && (supervisor.estops_sent() > 0 || supervisor.estop_standing()))
    std::printf("  leg bus ESTOP: sent %lld by the supervisor, %s at the end (docs/legbus.md \"ESTOP\")\n",
                static_cast<long long>(supervisor.estops_sent()),
                supervisor.estop_standing() ? "standing" : "released");
  if (!trace_path.empty()) std::printf("  trace: %s (metadata %s.json)\n", trace_path.c_str(), trace_path.c_str());
  if (!log_path.empty())
    std::printf("  log: %s (%lld messages%s)\n", log_path.c_str(), static_cast<long long>(recorder->logged()),
                bus ? (", " + std::to_string(recorder->frames_logged()) + " CAN frames").c_str() : "");
  if (o.stats && inproc)  // the dispatcher counts what is published
    for (const auto& [channel, c] : inproc->stats()) stats[channel] = {c.messages, c.bytes};
  if (o.stats) print_stats(stats);
  return status;
}
