// asv_vehicle: the VehicleNode as a process (docs/processes.md, docs/vehicle.md). Runs until
// SIGINT/SIGTERM, then exits 0.
#include <cstdio>

#include "asv/cli.hpp"
#include "asv/vehicle_node.hpp"

int main(int argc, char** argv) {
  using namespace asv;
  CLI::App app{"ASV vehicle: the simulated machine (held actuators, sticky contacts, foot slip)", "asv_vehicle"};
  CommonOptions common{kDefaultLcmUrl, "vehicle"};
  add_common_options(app, common);
  bool no_ack = false;
  app.add_flag("--no-ack", no_ack, "realtime: publish VEHICLE_STATE per BODY_STATE but no TICK_ACK");
  if (int rc = parse_command_line(app, argc, argv); rc >= 0) return rc;
  const std::string& me = common.name;
  install_stop_signals();
  lcm::LCM lcm(common.lcm_url);
  if (!lcm.good()) {
    log_line(me, "cannot open LCM at " + common.lcm_url);
    return 1;
  }
  VehicleNodeOptions vo;
  vo.name = me;
  vo.acknowledge = !no_ack;
  VehicleNode node(lcm, vo);
  const bool ok = serve(lcm, me, node.counters(), [&] { return node.last_tick(); });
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
  return 0;
}
