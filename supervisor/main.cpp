// asv_supervisor: the SupervisorNode as a process (docs/processes.md).
#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "asv/cli.hpp"
#include "asv/command_auth.hpp"
#include "asv/fault_kinds.hpp"
#include "asv/legbus/bus.hpp"
#include "asv/law_options.hpp"
#include "asv/zmp_options.hpp"
#include "asv/legbus/leg_bus_plan.hpp"
#include "asv/scenario.hpp"
#include "asv/supervisor_node.hpp"

int main(int argc, char** argv) {
  using namespace asv;
  CLI::App app{"ASV supervisor: stability, gait period, commands to the six legs", "asv_supervisor"};
  CommonOptions common{kDefaultLcmUrl, "supervisor"};
  add_common_options(app, common);
  std::string scenario_path, gait_name = "wave", stats_path,
                             wait_for = "leg1,leg2,leg3,leg4,leg5,leg6,recorder,terrain";
  bool realtime = false, lockstep = false, check = false, fault_kinds = false;
  double rate = 0.0, duration = 0.0, start_timeout = 10.0;
  int reply_timeout_ms = 250;
  double max_tick_rate = 0.0;
  std::vector<std::string> acks;
  app.add_option("--scenario", scenario_path,
                 "scenario file (JSON); without it the vehicle stands and waits for DRIVER_COMMAND");
  auto* rt = app.add_flag("--realtime", realtime, "tick at a fixed rate of wall clock (default)");
  auto* ls = app.add_flag("--lockstep", lockstep, "start tick k+1 when tick k is complete");
  rt->excludes(ls);
  app.add_option("--rate", rate, "realtime rate [Hz]: dt = 1/rate (default: the scenario's dt, else 100 Hz)")
      ->check(CLI::Range(1.0, 10000.0))
      ->excludes(ls);
  app.add_option("--duration", duration, "simulated time [s] (overrides the scenario's)")->check(CLI::PositiveNumber);
  app.add_option("--gait", gait_name, "gait without a scenario")->check(CLI::IsMember({"wave", "ftl"}));
  app.add_option("--ack", acks, "lockstep participants that acknowledge every tick (default: recorder)");
  app.add_option("--wait-for", wait_for, "heartbeat names to wait for before tick 1 (comma-separated; empty: none)")
      ->capture_default_str();
  app.add_option("--start-timeout", start_timeout, "seconds to wait for those heartbeats")->check(CLI::PositiveNumber);
  app.add_option("--reply-timeout-ms", reply_timeout_ms,
                 "lockstep: a leg state missing this long makes the leg faulty; a missing acknowledgement ends the run")
      ->check(CLI::Range(1, 600000))
      ->capture_default_str();
  app.add_option("--max-tick-rate", max_tick_rate,
                 "lockstep: begin at most HZ ticks per second of wall clock (a paced run; the trace is the same)")
      ->check(CLI::Range(0.01, 100000.0))
      ->excludes(rt);
  FaultOptions fault;
  int heartbeat_timeout_ms = 350;
  add_fault_options(app, fault, "a leg is faulty at its N-th consecutive missed state (realtime)");
  app.add_option("--heartbeat-timeout-ms", heartbeat_timeout_ms, "a leg whose HEARTBEAT stops this long is faulty")
      ->check(CLI::Range(1, 600000))
      ->capture_default_str();
  legbus::LegBusOptions bus_opt;  // the leg bus: the supervisor hears it and sends the ESTOP (docs/legbus.md "ESTOP")
  legbus::add_leg_bus_options(app, bus_opt);
  bool rebuild = false;
  double rebuild_timeout = 5.0;
  app.add_flag("--rebuild", rebuild,
               "a restarted supervisor: rebuild from the recorder's held BODY_STATE / LEG_COMMAND and the legs' "
               "states, then walk on (docs/fault_tolerance.md \"Supervisor restart\")");
  app.add_option("--rebuild-timeout", rebuild_timeout,
                 "with --rebuild: seconds to wait for what it needs (then exit 1)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  int ack_restart_wait_ms = 3000;
  app.add_option("--ack-restart-wait-ms", ack_restart_wait_ms,
                 "lockstep: a participant whose TICK_ACK is missing and whose HEARTBEAT stopped (it died) is waited "
                 "for this long to come back, then the tick goes on without its acknowledgement (0: the run fails)")
      ->check(CLI::Range(0, 600000))
      ->capture_default_str();
  std::string command_key;
  app.add_option("--command-key", command_key,
                 "take DRIVER_COMMAND only signed with the key in FILE, on DRIVER_COMMAND_SIGNED; plain ones are "
                 "refused (docs/security.md \"Authenticated commands\")")
      ->type_name("FILE");
  LawOptions laws;
  add_law_options(app, laws);
  ZmpOptions zmp;  // --decel-law, --stability, --zmp-margin-min
  add_zmp_options(app, zmp);
  bool dynamics = false;
  app.add_flag("--dynamics", dynamics,
               "publish the dynamics estimate on DYNAMICS each tick (forces, ZMP, actuator loads; docs/dynamics.md); "
               "also the scenario key \"dynamics\": true");
  app.add_option("--stats-json", stats_path, "write tick and latency statistics here at exit");
  app.add_flag("--check", check, "validate the scenario, print its options as JSON and exit");
  app.add_flag("--fault-kinds", fault_kinds,
               "print the fault vocabulary (kinds, targets, parameters; asv/fault_kinds.hpp) as JSON and exit");
  if (int rc = parse_command_line(app, argc, argv); rc >= 0) return rc;
  if (fault_kinds) {
    std::cout << fault_kinds_json().dump(2) << "\n";
    return 0;
  }

  const std::string& me = common.name;
  SupervisorOptions so;
  so.name = me;
  so.realtime = !lockstep;
  double run_seconds = duration;
  if (!scenario_path.empty()) {
    Scenario sc;
    try {
      sc = load_scenario(scenario_path);
    } catch (const ScenarioError& e) {
      std::fprintf(stderr, "asv_supervisor: %s\n", e.what());
      return 2;
    }
    apply_law_options(laws, sc.period_law, sc.steering_law);
    apply_centroid_option(laws, sc.steering_centroid);
    apply_zmp_options(zmp, sc.zmp);
    if (check) {
      std::cout << sc.options_json().dump(2) << "\n";
      return 0;
    }
    so = supervisor_options(sc);
    so.name = me;
    so.realtime = !lockstep;
    if (run_seconds <= 0.0) run_seconds = sc.duration;
  } else {
    if (check) {
      std::fprintf(stderr, "asv_supervisor: --check needs --scenario\n");
      return 2;
    }
    so.gait = gait_name == "ftl" ? Gait::Ftl : Gait::Wave;
    apply_law_options(laws, so.walk.period_law, so.walk.steering_law);
    apply_centroid_option(laws, so.walk.steering_centroid);
    apply_zmp_options(zmp, so.walk.zmp);
  }
  if (rate > 0.0) so.walk.dt = 1.0 / rate;
  so.run_ticks = run_seconds > 0.0 ? std::llround(run_seconds / so.walk.dt) : 0;
  if (!acks.empty()) so.ack_nodes = acks;
  so.wait_for.clear();
  for (std::size_t a = 0; a < wait_for.size();) {
    const std::size_t b = std::min(wait_for.find(',', a), wait_for.size());
    if (b > a) so.wait_for.push_back(wait_for.substr(a, b - a));
    a = b + 1;
  }
  so.start_timeout_us = std::llround(start_timeout * 1e6);
  so.reply_timeout_us = int64_t{reply_timeout_ms} * 1000;
  so.min_tick_period_us = max_tick_rate > 0.0 ? std::llround(1e6 / max_tick_rate) : 0;
  so.miss_limit = fault.miss_limit;
  so.heartbeat_timeout_us = int64_t{heartbeat_timeout_ms} * 1000;
  so.auto_resume = so.auto_resume || fault.auto_resume;
  so.containment = !fault.no_containment;
  so.rebuild = rebuild;
  so.dynamics = so.dynamics || dynamics;
  so.ack_restart_wait_us = int64_t{ack_restart_wait_ms} * 1000;
  so.rebuild_timeout_us = std::llround(rebuild_timeout * 1e6);
  if (!load_command_key_option(command_key, me, so.command_key)) return 2;

  install_stop_signals();
  lcm::LCM lcm(common.lcm_url);
  if (!lcm.good()) {
    log_line(me, "cannot open LCM at " + common.lcm_url + " (inside a network namespace with a 224.0.0.0/4 route?)");
    return 1;
  }
  SupervisorNode sup(lcm, so);
  legbus::OpenedLegBuses buses;  // the ESTOP's buses: heard and, at a safe stop it cannot otherwise reach, sent on
  if (bus_opt.on()) {
    if (int rc = legbus::open_leg_buses(bus_opt, legbus::Endpoints::kEachBus, 0, me, "leg bus", buses); rc != 0)
      return rc;
    std::vector<legbus::Bus*> ptrs;
    std::vector<std::string> names;
    for (std::size_t i = 0; i < buses.endpoints.size(); ++i) {
      ptrs.push_back(buses.endpoints[i].get());
      names.push_back(buses.plan.name(buses.bus[i]));
    }
    sup.attach_leg_buses(ptrs, names);
  }
  HeartbeatPublisher hb(lcm, me, &sup.counters());
  hb.set_state(heartbeat_t::STATE_STARTING);
  log_line(me, std::string(so.realtime ? "realtime" : "lockstep") + ", dt " + std::to_string(so.walk.dt) + " s, " +
                   (so.run_ticks ? std::to_string(so.run_ticks) + " ticks" : std::string("until stopped")) +
                   (scenario_path.empty() ? ", no scenario: standing, waiting for DRIVER_COMMAND"
                                          : ", scenario " + scenario_path));
  const bool ok = run_loop(
      lcm,
      [&](int64_t now) {
        sup.service_buses();  // every 10 ms at least, and after every message
        sup.poll(now);
        if (sup.started()) hb.set_state(heartbeat_t::STATE_RUNNING);
        hb.set_tick(sup.tick());
        hb.poll(now);
      },
      [&] { return sup.wakeup(); }, [&] { return sup.finished() || sup.failed(); });
  hb.set_state(heartbeat_t::STATE_STOPPING);
  hb.publish_now();
  if (!stats_path.empty()) {
    std::ofstream f(stats_path);
    f << sup.stats_json() << "\n";
    if (!f) log_line(me, stats_path + ": cannot write the statistics");
  }
  if (!ok) {
    log_line(me, "LCM error");
    return 1;
  }
  if (sup.failed()) {
    log_line(me, "FAILED: " + sup.failure());
    return 1;
  }
  log_line(me, (sup.finished() ? "run finished after " : "stopped after ") + std::to_string(sup.completed()) +
                   " ticks; late leg states " + std::to_string(sup.late_leg_states()));
  if (!sup.unrecovered().empty()) {
    log_line(me, "FAILED: " + sup.unrecovered());
    return 1;
  }
  return 0;
}
