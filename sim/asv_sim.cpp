// asv_sim SCENARIO.json [--trace OUT.csv] [--log OUT.lcmlog] [--quiet]
// Runs the supervisor, six leg controllers, the terrain model and the recorder in one process over
// LCM's memq:// in lockstep: the same scenario always gives the same trace, byte for byte.
// Exit status: 0 success, 1 failure at run time, 2 bad input or usage, 130 after Ctrl-C.
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "asv/leg_node.hpp"
#include "asv/recorder_node.hpp"
#include "asv/scenario.hpp"
#include "asv/supervisor_node.hpp"
#include "asv/terrain_node.hpp"
#include "asv/vehicle_node.hpp"
#include "asv_version.hpp"

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
void on_signal(int) { g_interrupted = 1; }

const char* kUsage =
    "usage: asv_sim SCENARIO.json [--trace OUT.csv] [--log OUT.lcmlog] [--quiet]\n"
    "  Runs every node in one process over memq:// in lockstep (deterministic).\n"
    "  --trace F   write the trace CSV to F (and the run's metadata to F.json)\n"
    "  --log F     write a lossless LCM event log of every message to F\n"
    "  --quiet     no progress lines\n";

int usage_error(const std::string& msg) {
  std::fprintf(stderr, "asv_sim: %s\n%s", msg.c_str(), kUsage);
  return 2;
}

double seconds_since(const std::chrono::steady_clock::time_point& t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario_path, trace_path, log_path;
  bool quiet = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--trace" || a == "--log") {
      if (i + 1 >= argc) return usage_error(a + " needs a file name");
      (a == "--trace" ? trace_path : log_path) = argv[++i];
    } else if (a == "--quiet") {
      quiet = true;
    } else if (!a.empty() && a[0] == '-') {
      return usage_error("unknown option " + a);
    } else if (scenario_path.empty()) {
      scenario_path = a;
    } else {
      return usage_error("more than one scenario given ('" + scenario_path + "' and '" + a + "')");
    }
  }
  if (scenario_path.empty()) return usage_error("no scenario given");

  asv::Scenario sc;
  try {
    sc = asv::load_scenario(scenario_path);
  } catch (const asv::ScenarioError& e) {
    std::fprintf(stderr, "asv_sim: %s\n", e.what());
    return 2;
  }

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const auto t0 = std::chrono::steady_clock::now();

  lcm::LCM lcm("memq://");
  if (!lcm.good()) {
    std::fprintf(stderr, "asv_sim: cannot create the in-process LCM (memq://)\n");
    return 1;
  }

  std::unique_ptr<asv::RecorderNode> recorder;
  try {
    recorder = std::make_unique<asv::RecorderNode>(lcm, asv::RecorderOptions{trace_path, log_path});
  } catch (const std::exception& e) {
    std::fprintf(stderr, "asv_sim: %s\n", e.what());
    return 2;
  }
  asv::TerrainNode terrain(lcm);
  std::vector<std::unique_ptr<asv::LegNode>> legs;
  for (int leg = 1; leg <= asv::kNumLegs; ++leg) legs.push_back(std::make_unique<asv::LegNode>(lcm, leg));

  asv::VehicleNode vehicle(lcm);  // the simulated machine: an observer (no feedback into control)
  asv::SupervisorOptions so = asv::supervisor_options(sc);
  so.ack_nodes = {"recorder", "vehicle"};
  asv::SupervisorNode supervisor(lcm, so);

  terrain.publish_now();
  supervisor.start();
  const int64_t total = sc.ticks();
  auto last_progress = t0;
  int status = 0;
  while (!supervisor.finished()) {
    if (g_interrupted) {
      status = 130;
      break;
    }
    const int r = lcm.handleTimeout(1000);
    if (r < 0) {
      std::fprintf(stderr, "asv_sim: LCM error while handling messages\n");
      status = 1;
      break;
    }
    if (r == 0 && !supervisor.finished()) {
      std::fprintf(stderr, "asv_sim: no message for 1 s at tick %lld; still waiting for: %s\n",
                   static_cast<long long>(supervisor.tick()), supervisor.waiting_for().c_str());
      status = 1;
      break;
    }
    const auto now = std::chrono::steady_clock::now();
    if (!quiet && std::chrono::duration<double>(now - last_progress).count() >= 2.0) {
      last_progress = now;
      std::fprintf(stderr, "asv_sim: t = %.2f / %.2f s (%3.0f %%)\n", supervisor.completed() * sc.dt,
                   total * sc.dt, 100.0 * supervisor.completed() / std::max<int64_t>(total, 1));
    }
  }
  // deliver what is still queued (the last row's acknowledgement, events) to the log
  while (lcm.handleTimeout(0) > 0) {
  }
  const double wall = seconds_since(t0);
  try {
    recorder->close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "asv_sim: %s\n", e.what());
    return 1;
  }

  const asv::RunSummary& s = recorder->summary();
  if (!trace_path.empty()) {
    nlohmann::json meta;
    meta["version"] = ASV_GIT_VERSION;
    meta["program"] = "asv_sim";
    meta["transport"] = "memq://";
    meta["clock"] = "lockstep";
    meta["scenario"] = sc.options_json();
    meta["options"] = {{"trace", trace_path}, {"log", log_path.empty() ? nlohmann::json(nullptr) : nlohmann::json(log_path)}};
    meta["complete"] = status == 0;
    meta["summary"] = nlohmann::json::parse(s.json());
    meta["vehicle"] = {{"max_slip_m", vehicle.max_slip()}, {"silent_leg_ticks", vehicle.silent_leg_ticks()}};
    std::ofstream m(trace_path + ".json", std::ios::binary);
    m << meta.dump(2) << "\n";
    if (!m) {
      std::fprintf(stderr, "asv_sim: %s.json: cannot write the run metadata\n", trace_path.c_str());
      return 1;
    }
  }
  std::printf("%s: %s (%s), %s\n", sc.name.c_str(), sc.path.c_str(), asv::to_string(sc.gait),
              status == 130 ? "interrupted" : status ? "FAILED" : "complete");
  std::fputs(s.text(wall).c_str(), stdout);
  std::printf("  vehicle: max foot slip %.3g m, silent leg-ticks %lld\n", vehicle.max_slip(),
              static_cast<long long>(vehicle.silent_leg_ticks()));
  if (!trace_path.empty()) std::printf("  trace: %s (metadata %s.json)\n", trace_path.c_str(), trace_path.c_str());
  if (!log_path.empty())
    std::printf("  log: %s (%lld messages)\n", log_path.c_str(), static_cast<long long>(recorder->logged()));
  return status;
}
