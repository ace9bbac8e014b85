// asv_leg_controller --leg N: one LegNode as a process (docs/processes.md), optionally on the leg bus
// (docs/legbus.md "In the process set").
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "asv/cli.hpp"
#include "asv/command_auth.hpp"
#include "asv/leg_node.hpp"
#include "asv/legbus/leg_bus_plan.hpp"
#include "asv/legbus/leg_bus_port.hpp"
#include "asv/process.hpp"

int main(int argc, char** argv) {
  using namespace asv;
  CLI::App app{"ASV leg controller: foot trajectory and pantograph kinematics of one leg", "asv_leg_controller"};
  CommonOptions common;
  add_common_options(app, common);
  int leg = 0;
  app.add_option("--leg", leg, "leg number: left 1, 3, 5 and right 2, 4, 6, front to rear")
      ->required()
      ->check(CLI::Range(1, 6));
  LegNodeOptions lo;
  int hold_ms = 250;
  app.add_flag("--allow-fault-injection", lo.allow_fault_injection,
               "obey FAULT_INJECT (delay, drop, garble this leg's states); without it they are ignored");
  app.add_option("--hold-timeout-ms", hold_ms, "hold after max(--miss-limit ticks, this) without LEG_COMMAND")
      ->check(CLI::Range(1, 600000))
      ->capture_default_str();
  app.add_option("--miss-limit", lo.miss_limit, "ticks without LEG_COMMAND before the hold (with --hold-timeout-ms)")
      ->type_name("N")
      ->check(integer_in(kMinMissLimit, kMaxMissLimit))
      ->capture_default_str();
  std::string command_key;
  app.add_option("--command-key", command_key,
                 "take FAULT_INJECT only signed with the key in FILE, on FAULT_INJECT_SIGNED; plain ones are refused "
                 "(docs/security.md \"Authenticated commands\")")
      ->type_name("FILE");
  app.add_flag("--terrain", lo.terrain,
               "the scenario has a terrain (docs/terrain.md): keep the elevation map (TERRAIN_TILE), touch down by the "
               "plant's contact (GROUND_CONTACT), search footholds on the map (FOOTHOLD_PROBE, TOUCHDOWN)");
  std::string swing = "listing";
  app.add_option("--swing-profile", swing,
                 "the path of a foot in the air: listing (ft_traj.c, constant speeds) or smooth (leaves and meets the "
                 "ground at rest; level ground only; docs/dynamics.md \"A smooth swing\")")
      ->check(CLI::IsMember({"listing", "smooth"}))
      ->capture_default_str();
  legbus::LegBusOptions bus_options;
  legbus::add_leg_bus_options(app, bus_options);
  double feedback_wait_ms = 125.0;
  app.add_option("--feedback-wait-ms", feedback_wait_ms,
                 "with --leg-bus: the longest wait for the tick's feedback after the setpoint; then LEG_STATE goes "
                 "out with the feedback missing (lockstep: at most half the supervisor's --reply-timeout-ms; "
                 "realtime: less than the tick)")
      ->check(CLI::Range(0.01, 60000.0))
      ->capture_default_str();
  double dt = 0.01;
  app.add_option("--dt", dt,
                 "with --leg-bus: the tick [s] (the scenario's dt, or 1/--rate): sets the corrupt-feedback rule's N "
                 "(legbus::reject_ticks_for, docs/legbus.md \"Faults\": 8 at 100 Hz)")
      ->check(CLI::Range(1e-5, 10.0))
      ->capture_default_str();
  if (int rc = parse_command_line(app, argc, argv); rc >= 0) return rc;
  lo.swing = swing == "smooth" ? SwingProfile::Smooth : SwingProfile::Listing;
  if (lo.terrain && lo.swing == SwingProfile::Smooth) {
    std::fprintf(stderr, "--swing-profile smooth is for level ground; not with --terrain (docs/dynamics.md)\n");
    return 2;
  }
  const std::string me = common.name.empty() ? "leg" + std::to_string(leg) : common.name;
  if (!load_command_key_option(command_key, me, lo.command_key)) return 2;

  // the leg's bus (checked before anything starts: a bad spec is a usage error)
  legbus::OpenedLegBuses opened;
  if (bus_options.on())
    if (int rc = legbus::open_leg_buses(bus_options, legbus::Endpoints::kOneLeg, leg, me, "leg bus", opened); rc != 0)
      return rc;
  legbus::Bus* bus = opened.endpoints.empty() ? nullptr : opened.endpoints.front().get();

  install_stop_signals();
  lcm::LCM lcm(common.lcm_url);
  if (!lcm.good()) {
    log_line(me, "cannot open LCM at " + common.lcm_url);
    return 1;
  }
  lo.hold_timeout_us = int64_t{hold_ms} * 1000;
  lo.name = me;
  lo.bus_latency = bus != nullptr;  // LEG_ACTUATORS_N.latency_us on the wall clock
  LegNode node(lcm, leg, lo, wall_clock_us, monotonic_us, [&](const std::string& s) { log_line(me, s); });
  ServeHooks hooks;
  hooks.wakeup = [&] { return node.wakeup(); };
  hooks.state = [&] { return node.heartbeat_state(); };
  hooks.poll = [&](int64_t now) { node.poll(now); };
  // the wait for feedback of the tick whose setpoint went out last (LegNode::bus_deadline() ends it)
  const int64_t wait_us = std::max<int64_t>(1, std::llround(feedback_wait_ms * 1000.0));
  int64_t waiting_tick = -1, waiting_since = 0;
  if (bus) {
    legbus::LegBusPortConfig port;
    port.reject_ticks = legbus::reject_ticks_for(1.0 / dt);  // as asv_sim (sim/src/leg_bus_engine.cpp)
    node.attach_bus(bus, port);
    hooks.fds.push_back(bus->fd());
    hooks.poll = [&](int64_t now) {
      node.poll(now);
      node.service_bus();  // feedback k ends the wait (LEG_STATE_N k, LEG_ACTUATORS_N k)
      node.bus_advance(now);
      if (!node.awaiting_feedback()) return;
      if (node.last_tick() != waiting_tick) waiting_tick = node.last_tick(), waiting_since = now;
      if (now - waiting_since >= wait_us) node.bus_deadline();
    };
    hooks.wakeup = [&] {
      const int64_t w = node.wakeup();
      if (!node.awaiting_feedback() || node.last_tick() != waiting_tick) return w;
      const int64_t d = waiting_since + wait_us;
      return w > 0 ? std::min(w, d) : d;
    };
    // no HEARTBEAT (so the supervisor does not start) before this controller has heard its actuator node: its
    // first setpoint then goes out behind the node's NMT start, as in asv_sim
    hooks.ready = [&] { return node.bus_port()->node_state().has_value(); };
  }
  const bool ok = serve(
      lcm, me, node.counters(), [&] { return node.last_tick(); }, hooks);
  if (!ok) {
    log_line(me, "LCM error");
    return 1;
  }
  log_line(me, "stopped after tick " + std::to_string(node.last_tick()));
  if (bus) {
    const auto& c = node.bus_port()->counters();
    const auto& e = node.bus_port()->feedback_checks();
    const auto& b = bus->counters();
    log_line(me, "leg bus: " + std::to_string(c.setpoints_sent) + " setpoints, " + std::to_string(e.accepted) +
                     " feedback accepted, " + std::to_string(c.missing_feedback) + " ticks without feedback, " +
                     std::to_string(e.lost) + " lost (E2E), " + std::to_string(c.faults) + " actuator faults; " +
                     "bus endpoint " + b.to_json());
  }
  return 0;
}
