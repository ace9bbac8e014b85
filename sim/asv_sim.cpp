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
#include "asv/run_metadata.hpp"
#include "asv/scenario.hpp"
#include "asv/supervisor_node.hpp"
#include "asv/terrain_node.hpp"
#include "asv/vehicle_node.hpp"
#include "asv/event_t.hpp"
#include "asv/fault_inject_t.hpp"
#include "asv/messages.hpp"
#include "asv/process.hpp"
#include "asv_version.hpp"

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
void on_signal(int) { g_interrupted = 1; }

const char* kUsage =
    "usage: asv_sim SCENARIO.json [--trace OUT.csv] [--log OUT.lcmlog] [--quiet] [--auto-resume]\n"
    "               [--miss-limit N] [--no-containment]\n"
    "  Runs every node in one process over memq:// in lockstep (deterministic), including the\n"
    "  scenario's faults (docs/fault_tolerance.md): a tick ends when nothing more can arrive.\n"
    "  --trace F          write the trace CSV to F (and the run's metadata to F.json)\n"
    "  --log F            write a lossless LCM event log of every message to F\n"
    "  --quiet            no progress lines\n"
    "  --auto-resume      resume walking at once after a recovery (as \"auto_resume\": true)\n"
    "  --miss-limit N     a leg is faulty at its N-th consecutive missed state (default 2)\n"
    "  --no-containment   TESTS ONLY: detect faults but keep walking\n";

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
  bool quiet = false, auto_resume = false, no_containment = false;
  int miss_limit = 2;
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
    } else if (a == "--auto-resume") {
      auto_resume = true;
    } else if (a == "--no-containment") {
      no_containment = true;
    } else if (a == "--miss-limit") {
      if (i + 1 >= argc) return usage_error("--miss-limit needs a number");
      char* end = nullptr;
      const long n = std::strtol(argv[++i], &end, 10);
      if (!end || *end || n < 1 || n > 1000)
        return usage_error(std::string("--miss-limit ") + argv[i] + ": expected an integer 1..1000");
      miss_limit = static_cast<int>(n);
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
  for (const asv::ScenarioFault& f : sc.faults)
    if (f.kind == asv::ScenarioFault::Kind::KillSupervisor) {
      std::fprintf(stderr,
                   "asv_sim: %s: faults[%d]: a kill of the supervisor is not simulated in process (every leg would "
                   "hold on wall clock); run it with ./asv up\n",
                   sc.path.c_str(), f.index);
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
  const double dt = sc.dt;
  int64_t sim_now_us = 0;  // simulated time: the leg controllers' timers (delays) run on it
  auto sim_clock = [&sim_now_us] { return sim_now_us; };
  auto make_leg = [&](int leg) {
    asv::LegNodeOptions lo;
    lo.allow_fault_injection = true;  // faults come from the scenario
    lo.stale_us = 0;                  // no wall-clock staleness in process
    lo.miss_limit = miss_limit;
    return std::make_unique<asv::LegNode>(lcm, leg, lo, asv::wall_clock_us, sim_clock);
  };
  std::vector<std::unique_ptr<asv::LegNode>> legs;
  for (int leg = 1; leg <= asv::kNumLegs; ++leg) legs.push_back(make_leg(leg));

  asv::VehicleNode vehicle(lcm);  // the simulated machine: an observer (no feedback into control)
  asv::SupervisorOptions so = asv::supervisor_options(sc);
  so.ack_nodes = {"recorder", "vehicle"};
  so.external_clock = true;
  so.miss_limit = miss_limit;
  so.auto_resume = so.auto_resume || auto_resume;
  so.containment = !no_containment;
  asv::SupervisorNode supervisor(lcm, so);

  // ---- the scenario's faults, in process (docs/fault_tolerance.md)
  std::size_t next_fault = 0;
  std::vector<std::pair<int64_t, int>> restarts;  // (tick before which it happens, leg)
  auto sim_event = [&](int16_t kind, int leg, int64_t tick, const std::string& text) {
    asv::publish(lcm, "EVENT",
                 asv::make_event(
                     kind == asv::event_t::KIND_PROCESS_RESTARTED ? asv::event_t::SEV_INFO : asv::event_t::SEV_WARNING,
                     kind, static_cast<int8_t>(leg), "sim", tick, tick * dt, text, asv::wall_clock_us()));
  };
  auto inject = [&](int leg, int8_t kind, const asv::ScenarioFault& f) {
    asv::fault_inject_t m{};
    m.utime = asv::wall_clock_us();
    m.seq = f.index + 1;
    m.leg = static_cast<int8_t>(leg);
    m.kind = kind;
    m.delay_s = f.delay_s;
    m.fraction = f.fraction;
    m.seed = f.seed;
    asv::set_text(m.source, "sim");
    asv::publish(lcm, "FAULT_INJECT", m);
  };
  auto restart = [&](int leg, int64_t k) {
    legs[leg - 1] = make_leg(leg);
    sim_event(asv::event_t::KIND_PROCESS_RESTARTED, leg, k, "leg" + std::to_string(leg) + " restarted (a fresh node)");
  };
  // Faults and restarts that act before tick `next` starts (k = round(t/dt) + 1).
  auto apply_faults = [&](int64_t next) {
    using K = asv::ScenarioFault::Kind;
    const int64_t k = next - 1;
    for (auto it = restarts.begin(); it != restarts.end();) {
      if (it->first <= next) {
        if (!legs[it->second - 1]) restart(it->second, k);
        it = restarts.erase(it);
      } else {
        ++it;
      }
    }
    while (next_fault < sc.faults.size() && std::llround(sc.faults[next_fault].t / dt) + 1 <= next) {
      const asv::ScenarioFault& f = sc.faults[next_fault++];
      auto& node = legs[f.leg - 1];
      const std::string what = std::string("faults[") + std::to_string(f.index) + "]: " + asv::to_string(f.kind) +
                               " leg " + std::to_string(f.leg);
      if (!node && f.kind != K::Restart) {
        std::fprintf(stderr, "asv_sim: t = %.2f s: %s: leg %d is not running (killed); ignored\n", k * dt, what.c_str(),
                     f.leg);
        continue;
      }
      if (f.kind != K::Restart) sim_event(asv::event_t::KIND_FAULT_INJECTED, f.leg, k, what + " (simulated)");
      switch (f.kind) {
        case K::Kill:
          node.reset();
          sim_event(asv::event_t::KIND_PROCESS_DIED, f.leg, k, "leg" + std::to_string(f.leg) + " killed (simulated)");
          if (sc.auto_restart) restarts.emplace_back(next + std::llround(sc.restart_backoff / dt), f.leg);
          break;
        case K::Freeze:
          node->set_paused(true);
          break;
        case K::Thaw:
          node->set_paused(false);
          break;
        case K::Delay:
        case K::Drop:
        case K::Garble:
        case K::Clear:  // FAULT_INJECT of the vocabulary's kind (asv/fault_kinds.hpp)
          inject(f.leg, static_cast<int8_t>(asv::fault_kind_info(f.kind).inject_kind), f);
          break;
        case K::Restart:
          restart(f.leg, k);
          break;
        case K::KillSupervisor:
          break;  // refused at load
      }
    }
  };

  const int64_t total = sc.ticks();
  auto last_progress = t0;
  int status = 0;
  // every message that can be delivered now; -1 on an LCM error
  auto drain = [&]() -> int {
    int n = 0, r;
    while ((r = lcm.handleTimeout(0)) > 0) ++n;
    return r < 0 ? -1 : n;
  };
  apply_faults(1);
  terrain.publish_now();
  supervisor.start();
  while (!supervisor.finished()) {
    if (g_interrupted) {
      status = 130;
      break;
    }
    if (drain() < 0) {
      std::fprintf(stderr, "asv_sim: LCM error while handling messages\n");
      status = 1;
      break;
    }
    const int64_t k = supervisor.tick();
    // the end of tick k: delayed states due before it, then whatever has not come is missed
    sim_now_us = std::llround(k * dt * 1e6) - 1;
    for (auto& l : legs)
      if (l) l->poll(sim_now_us);
    drain();
    if (!supervisor.tick_complete()) {
      supervisor.boundary();
      drain();
    }
    if (!supervisor.tick_complete()) {
      std::fprintf(stderr, "asv_sim: tick %lld cannot complete: %s\n", static_cast<long long>(k),
                   supervisor.failed() ? supervisor.failure().c_str()
                                       : ("still waiting for: " + supervisor.waiting_for()).c_str());
      status = 1;
      break;
    }
    apply_faults(k + 1);
    drain();
    sim_now_us = std::llround(k * dt * 1e6);
    supervisor.next_tick();
    const auto now = std::chrono::steady_clock::now();
    if (!quiet && std::chrono::duration<double>(now - last_progress).count() >= 2.0) {
      last_progress = now;
      std::fprintf(stderr, "asv_sim: t = %.2f / %.2f s (%3.0f %%)\n", supervisor.completed() * sc.dt, total * sc.dt,
                   100.0 * supervisor.completed() / std::max<int64_t>(total, 1));
    }
  }
  if (status == 0 && !supervisor.unrecovered().empty()) {
    std::fprintf(stderr, "asv_sim: %s\n", supervisor.unrecovered().c_str());
    status = 1;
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
    asv::RunMetadata meta;
    meta.version = ASV_GIT_VERSION;
    meta.program = "asv_sim";
    meta.transport = "memq://";
    meta.clock = "lockstep";
    meta.scenario = sc.options_json();
    meta.options = {{"trace", trace_path},
                    {"log", log_path.empty() ? nlohmann::json(nullptr) : nlohmann::json(log_path)}};
    meta.complete = status == 0;
    meta.summary = nlohmann::json::parse(s.json());
    meta.extra["vehicle"] = {{"max_slip_m", vehicle.max_slip()}, {"silent_leg_ticks", vehicle.silent_leg_ticks()}};
    try {
      asv::write_run_metadata(asv::run_metadata_path(trace_path), meta);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "asv_sim: %s\n", e.what());
      return 1;
    }
  }
  std::printf("%s: %s (%s), %s\n", sc.name.c_str(), sc.path.c_str(), asv::to_string(sc.gait),
              status == 130 ? "interrupted"
              : status      ? "FAILED"
                            : "complete");
  std::fputs(s.text(wall).c_str(), stdout);
  std::printf("  vehicle: max foot slip %.3g m, silent leg-ticks %lld\n", vehicle.max_slip(),
              static_cast<long long>(vehicle.silent_leg_ticks()));
  if (!trace_path.empty()) std::printf("  trace: %s (metadata %s.json)\n", trace_path.c_str(), trace_path.c_str());
  if (!log_path.empty())
    std::printf("  log: %s (%lld messages)\n", log_path.c_str(), static_cast<long long>(recorder->logged()));
  return status;
}
