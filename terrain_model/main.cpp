// asv_terrain_model: the TerrainNode as a process (docs/processes.md, docs/terrain.md).
#include <unistd.h>

#include <memory>

#include "asv/cli.hpp"
#include "asv/process.hpp"
#include "asv/scenario.hpp"
#include "asv/terrain_node.hpp"

int main(int argc, char** argv) {
  using namespace asv;
  CLI::App app{
      "ASV terrain model: serves the ground (level checkerboard); with a scenario \"terrain\" also the "
      "rangefinder and the elevation map (TERRAIN_TILE)",
      "asv_terrain_model"};
  CommonOptions common{kDefaultLcmUrl, "terrain"};
  add_common_options(app, common);
  std::string scenario_path;
  bool no_ack = false;
  app.add_option("--scenario", scenario_path,
                 "the scenario file: with its \"terrain\", scan the true terrain on every BODY_STATE's scan tick and "
                 "publish the elevation map (docs/terrain.md)")
      ->type_name("F");
  app.add_flag("--no-ack", no_ack, "realtime: no TICK_ACK (in lockstep the supervisor waits for it: --ack terrain)");
  if (int rc = parse_command_line(app, argc, argv); rc >= 0) return rc;
  TerrainNodeOptions to;
  if (!scenario_path.empty()) {
    try {
      const Scenario sc = load_scenario(scenario_path);
      if (sc.terrain) {
        to.terrain = std::make_shared<const Terrain>(sc.terrain->spec);
        to.rangefinder = sc.terrain->rangefinder;
        to.acknowledge = !no_ack;
        to.name = common.name;
      }
    } catch (const ScenarioError& e) {
      log_line(common.name, e.what());
      return 2;
    }
  }
  install_stop_signals();
  lcm::LCM lcm(common.lcm_url);
  if (!lcm.good()) {
    log_line(common.name, "cannot open LCM at " + common.lcm_url);
    return 1;
  }
  TerrainNode node(lcm, wall_clock_us, to);
  if (node.mapping()) {  // it hears BODY_STATE: the rangefinder and the map (docs/terrain.md)
    ServeHooks hooks;
    hooks.poll = [&](int64_t) { node.poll(wall_clock_us()); };
    const bool ok = serve(
        lcm, common.name, node.counters(), [&] { return node.last_tick(); }, hooks);
    log_line(common.name, "stopped after tick " + std::to_string(node.last_tick()) + ": " + node.summary());
    return ok ? 0 : 1;
  }
  MessageCounters none;
  HeartbeatPublisher hb(lcm, common.name, &none);
  // It subscribes to nothing, so it never handles LCM: reading the socket would wake it for every
  // datagram of the set (docs/benchmarks.md). It only publishes, on its timers.
  while (!stop_requested()) {
    node.poll(wall_clock_us());
    hb.poll(monotonic_us());
    ::usleep(20000);
  }
  return 0;
}
