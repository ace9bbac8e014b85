// asv_terrain_model: the TerrainNode as a process (docs/processes.md).
#include <unistd.h>

#include "asv/cli.hpp"
#include "asv/terrain_node.hpp"

int main(int argc, char** argv) {
  using namespace asv;
  CLI::App app{"ASV terrain model: serves the ground (level checkerboard)", "asv_terrain_model"};
  CommonOptions common{kDefaultLcmUrl, "terrain"};
  add_common_options(app, common);
  if (int rc = parse_command_line(app, argc, argv); rc >= 0) return rc;
  install_stop_signals();
  lcm::LCM lcm(common.lcm_url);
  if (!lcm.good()) {
    log_line(common.name, "cannot open LCM at " + common.lcm_url);
    return 1;
  }
  TerrainNode node(lcm);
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
