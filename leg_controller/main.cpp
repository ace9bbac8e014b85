// asv_leg_controller --leg N: one LegNode as a process (docs/processes.md).
#include "asv/cli.hpp"
#include "asv/leg_node.hpp"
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
  if (int rc = parse_command_line(app, argc, argv); rc >= 0) return rc;
  const std::string me = common.name.empty() ? "leg" + std::to_string(leg) : common.name;
  install_stop_signals();
  lcm::LCM lcm(common.lcm_url);
  if (!lcm.good()) {
    log_line(me, "cannot open LCM at " + common.lcm_url);
    return 1;
  }
  lo.hold_timeout_us = int64_t{hold_ms} * 1000;
  lo.name = me;
  LegNode node(lcm, leg, lo, wall_clock_us, monotonic_us, [&](const std::string& s) { log_line(me, s); });
  ServeHooks hooks;
  hooks.poll = [&](int64_t now) { node.poll(now); };
  hooks.wakeup = [&] { return node.wakeup(); };
  hooks.state = [&] { return node.heartbeat_state(); };
  const bool ok = serve(
      lcm, me, node.counters(), [&] { return node.last_tick(); }, hooks);
  if (!ok) {
    log_line(me, "LCM error");
    return 1;
  }
  log_line(me, "stopped after tick " + std::to_string(node.last_tick()));
  return 0;
}
