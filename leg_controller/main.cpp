// asv_leg_controller --leg N: one LegNode as a process (docs/processes.md).
#include "asv/cli.hpp"
#include "asv/leg_node.hpp"

int main(int argc, char** argv) {
  using namespace asv;
  CLI::App app{"ASV leg controller: foot trajectory and pantograph kinematics of one leg", "asv_leg_controller"};
  CommonOptions common;
  add_common_options(app, common);
  int leg = 0;
  app.add_option("--leg", leg, "leg number: left 1, 3, 5 and right 2, 4, 6, front to rear")
      ->required()->check(CLI::Range(1, 6));
  if (int rc = parse_command_line(app, argc, argv); rc >= 0) return rc;
  const std::string me = common.name.empty() ? "leg" + std::to_string(leg) : common.name;
  install_stop_signals();
  lcm::LCM lcm(common.lcm_url);
  if (!lcm.good()) {
    log_line(me, "cannot open LCM at " + common.lcm_url);
    return 1;
  }
  LegNode node(lcm, leg);
  const bool ok = serve(lcm, me, node.counters(), [&] { return node.last_tick(); });
  if (!ok) {
    log_line(me, "LCM error");
    return 1;
  }
  log_line(me, "stopped after tick " + std::to_string(node.last_tick()));
  return 0;
}
