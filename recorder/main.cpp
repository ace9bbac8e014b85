// asv_recorder: the RecorderNode as a process (docs/processes.md).
#include <chrono>
#include <fstream>
#include <iostream>

#include "asv/cli.hpp"
#include "asv/recorder_node.hpp"

int main(int argc, char** argv) {
  using namespace asv;
  CLI::App app{"ASV recorder: trace CSV, LCM event log, run summary", "asv_recorder"};
  CommonOptions common{kDefaultLcmUrl, "recorder"};
  add_common_options(app, common);
  RecorderOptions ro;
  bool no_ack = false;
  std::string summary_path;
  app.add_option("--trace", ro.trace_path, "write the trace CSV here");
  app.add_option("--log", ro.log_path, "write an LCM event log of every message here");
  app.add_flag("--no-ack", no_ack, "realtime: no TICK_ACK; a row per BODY_STATE, with the newest state of late legs");
  app.add_option("--summary-json", summary_path, "write the run summary as JSON here at exit");
  if (int rc = parse_command_line(app, argc, argv); rc >= 0) return rc;
  ro.name = common.name;
  ro.acknowledge = !no_ack;
  ro.lockstep = !no_ack;
  const std::string& me = common.name;
  install_stop_signals();
  lcm::LCM lcm(common.lcm_url);
  if (!lcm.good()) {
    log_line(me, "cannot open LCM at " + common.lcm_url);
    return 1;
  }
  std::unique_ptr<RecorderNode> rec;
  try {
    rec = std::make_unique<RecorderNode>(lcm, ro);
  } catch (const std::exception& e) {
    log_line(me, e.what());
    return 2;
  }
  HeartbeatPublisher hb(lcm, me, &rec->counters());
  const auto t0 = std::chrono::steady_clock::now();
  const bool ok = run_loop(
      lcm,
      [&](int64_t now) {
        hb.set_tick(rec->rows());
        hb.poll(now);
      },
      [] { return int64_t{0}; }, [&] { return rec->run_finished(); });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  hb.set_state(heartbeat_t::STATE_STOPPING);
  hb.publish_now();
  int status = ok ? 0 : 1;
  try {
    rec->close();
  } catch (const std::exception& e) {
    log_line(me, e.what());
    status = 1;
  }
  std::cout << rec->summary().text(wall);
  if (!ro.trace_path.empty()) std::cout << "  trace: " << ro.trace_path << " (" << rec->rows() << " rows)\n";
  if (!ro.log_path.empty()) std::cout << "  log: " << ro.log_path << " (" << rec->logged() << " messages)\n";
  if (!summary_path.empty()) {
    std::ofstream f(summary_path);
    f << rec->summary().json() << "\n";
  }
  log_line(me, std::string(rec->run_finished() ? "run finished" : "stopped") + ": " + std::to_string(rec->rows()) +
                   " rows, " + std::to_string(rec->rows_with_late_legs()) + " with a late leg state");
  return status;
}
