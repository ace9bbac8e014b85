// asv_vehicle: the VehicleNode as a process (docs/processes.md, docs/vehicle.md), optionally with the six actuator
// boards on the leg bus (docs/legbus.md "In the process set"). Runs until SIGINT/SIGTERM, then exits 0.
#include <array>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "asv/cli.hpp"
#include "asv/command_auth.hpp"
#include "asv/legbus/leg_bus_plan.hpp"
#include "asv/scenario.hpp"
#include "asv/vehicle_node.hpp"

int main(int argc, char** argv) {
  using namespace asv;
  CLI::App app{"ASV vehicle: the simulated machine (held actuators, sticky contacts, foot slip)", "asv_vehicle"};
  CommonOptions common{kDefaultLcmUrl, "vehicle"};
  add_common_options(app, common);
  bool no_ack = false;
  app.add_flag("--no-ack", no_ack, "realtime: publish VEHICLE_STATE per BODY_STATE but no TICK_ACK");
  std::string scenario_path;  // the true terrain (docs/terrain.md)
  app.add_option("--scenario", scenario_path,
                 "the scenario file: its \"terrain\" is the ground the feet meet (GROUND_CONTACT; docs/terrain.md)")
      ->type_name("F");
  std::string plant = "kinematic", plant_model = default_plant_model();
  app.add_option("--plant", plant,
                 "kinematic: the kinematic plant alone (VEHICLE_STATE); mujoco: also the physical plant, PLANT_STATE "
                 "every tick (docs/dynamics.md)")
      ->check(CLI::IsMember({"kinematic", "mujoco"}))
      ->capture_default_str();
  app.add_option("--plant-model", plant_model, "with --plant mujoco: the model file (MJCF, models/generate.py)")
      ->capture_default_str();
  legbus::LegBusOptions bus_options;
  legbus::add_leg_bus_options(app, bus_options);
  double dt = 0.01;
  app.add_option("--dt", dt,
                 "with --leg-bus or --plant mujoco: the tick [s] (the scenario's dt, or 1/--rate): the actuator "
                 "boards' servo moves this long after each SYNC, and their load frame goes every 0.1 s in whole "
                 "ticks; the physical plant steps this long per tick")
      ->check(CLI::Range(1e-5, 10.0))
      ->capture_default_str();
  bool allow_fault_injection = false, vo_dynamics = false;
  app.add_flag("--dynamics", vo_dynamics,
               "the supervisor publishes DYNAMICS: with the leg bus the load frames carry its actuator loads instead "
               "of the static estimate (docs/dynamics.md)");
  app.add_flag("--allow-fault-injection", allow_fault_injection,
               "obey CAN_FAULT_INJECT (the leg bus's faults, carried out on the actuator boards at the next tick's "
               "start); without it they are counted as rejected and answered by a WARNING EVENT");
  std::string command_key;
  app.add_option("--command-key", command_key,
                 "take CAN_FAULT_INJECT only signed with the key in FILE, on CAN_FAULT_INJECT_SIGNED; plain ones are "
                 "refused (docs/security.md \"Authenticated commands\")")
      ->type_name("FILE");
  if (int rc = parse_command_line(app, argc, argv); rc >= 0) return rc;
  const std::string& me = common.name;
  std::shared_ptr<const CommandKey> key;
  if (!load_command_key_option(command_key, me, key)) return 2;

  // one bus endpoint per actuator board (on a shared bus six endpoints, as six CAN controllers on one cable)
  legbus::OpenedLegBuses opened;
  if (bus_options.on())
    if (int rc = legbus::open_leg_buses(bus_options, legbus::Endpoints::kEachLeg, 0, me, "leg bus", opened); rc != 0)
      return rc;
  const double bitrate = opened.plan.bitrate;
  std::array<legbus::Bus*, kNumLegs> buses{};
  for (std::size_t i = 0; i < opened.endpoints.size(); ++i) buses[i] = opened.endpoints[i].get();

  install_stop_signals();
  lcm::LCM lcm(common.lcm_url);
  if (!lcm.good()) {
    log_line(me, "cannot open LCM at " + common.lcm_url);
    return 1;
  }
  VehicleNodeOptions vo;
  vo.name = me;
  vo.acknowledge = !no_ack;
  vo.allow_fault_injection = allow_fault_injection;
  vo.command_key = key;
  vo.can_faults_at_tick_start = true;  // a CAN fault starts with the tick of the next LEG_COMMAND, as in asv_sim
  vo.plant = plant;
  vo.dynamics_loads = vo_dynamics;
  vo.plant_config.model_path = plant_model;
  vo.plant_config.dt = dt;
  if (!scenario_path.empty()) {
    try {
      const Scenario sc = load_scenario(scenario_path);
      if (sc.terrain) vo.model.terrain = vo.plant_config.terrain = std::make_shared<const Terrain>(sc.terrain->spec);
    } catch (const ScenarioError& e) {
      log_line(me, e.what());
      return 2;
    }
  }
  std::unique_ptr<VehicleNode> node_ptr;
  try {
    node_ptr = std::make_unique<VehicleNode>(lcm, vo);
  } catch (const std::exception& e) {
    log_line(me, e.what());
    return 2;
  }
  VehicleNode& node = *node_ptr;
  ServeHooks hooks;
  if (buses[0]) {
    for (int leg = 1; leg <= kNumLegs; ++leg) {
      legbus::ActuatorBoardConfig c;
      c.tick = dt;
      c.bitrate = bitrate;  // the babbler's frame time
      node.attach_bus(leg, buses[leg - 1], c);
      hooks.fds.push_back(buses[leg - 1]->fd());
    }
    node.bus_advance(monotonic_us());  // power-up: each board's boot-up heartbeat, then pre-operational
    hooks.poll = [&](int64_t now) {
      node.service_bus();  // setpoints, SYNC (latch, servo, feedback), NMT
      node.bus_advance(now);
    };
  }
  // A tick starts when its LEG_COMMAND arrives (the legs' setpoints, then SYNC, follow it): the CAN faults that
  // came since the last one are carried out there (docs/legbus.md "Faults"), so tick k is the first on which a
  // fault is observable, and the log says which k that was.
  MessageCounters tick_counters;
  Subscriptions tick_subs(lcm, tick_counters);
  int64_t started_tick = -1;
  std::array<bool, kNumLegs> babbling{};
  if (buses[0]) {
    tick_subs.on<leg_command_t>("LEG_COMMAND", [&](const leg_command_t& m, const std::string&) {
      if (m.tick == started_tick) return;
      started_tick = m.tick;
      const int64_t before = node.can_faults_applied();
      const int64_t now = monotonic_us();
      node.begin_tick(now);
      if (node.can_faults_applied() != before)
        log_line(me, "tick " + std::to_string(m.tick) + ": " + std::to_string(node.can_faults_applied() - before) +
                         " CAN fault(s) carried out (observable from this tick)");
      for (int leg = 1; leg <= kNumLegs; ++leg) {
        const legbus::Babbler* b = node.babbler(leg);
        const bool on = b != nullptr && b->active(1e-6 * static_cast<double>(now));
        if (on != babbling[leg - 1])
          log_line(me, "tick " + std::to_string(m.tick) + ": the babble of actuator " + std::to_string(leg) +
                           (on ? " floods its bus" : " has ended") + " (" + std::to_string(b ? b->sent() : 0) +
                           " frames so far)");
        babbling[leg - 1] = on;
      }
    });
  }
  const bool ok = serve(
      lcm, me, node.counters(), [&] { return node.last_tick(); }, hooks);
  if (!ok) {
    log_line(me, "LCM error");
    return 1;
  }
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "stopped after tick %lld: %lld states, max slip %.3g m, %lld silent leg-ticks, %lld resets",
                static_cast<long long>(node.last_tick()), static_cast<long long>(node.published()), node.max_slip(),
                static_cast<long long>(node.silent_leg_ticks()), static_cast<long long>(node.resets()));
  log_line(me, buf);
  if (const MujocoPlant* p = node.plant()) {
    std::snprintf(
        buf, sizeof buf, "physical plant: %lld ticks, pose error up to %.3g m and %.3g deg, max slip %.3g m, %s",
        static_cast<long long>(p->ticks()), p->max_position_error(), p->max_attitude_error() * 57.29577951308232,
        p->max_slip(), p->ever_tipped() ? "TIPPED" : "no tipping");
    log_line(me, buf);
  }
  if (buses[0]) {
    for (int leg = 1; leg <= kNumLegs; ++leg) {
      const legbus::ActuatorBoard* b = node.board(leg);
      const auto& c = b->counters();
      std::snprintf(buf, sizeof buf,
                    "actuator %d: %llu SYNCs, %llu latched, %llu feedback, %llu missed setpoints, %llu watchdog trips",
                    leg, static_cast<unsigned long long>(c.syncs), static_cast<unsigned long long>(c.latched),
                    static_cast<unsigned long long>(c.feedback_sent),
                    static_cast<unsigned long long>(c.missed_setpoints),
                    static_cast<unsigned long long>(c.watchdog_trips));
      log_line(me, buf);
    }
  }
  return 0;
}
