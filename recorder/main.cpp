// asv_recorder: the RecorderNode as a process (docs/processes.md). With --run-metadata it only
// writes a trace's run metadata (asv/run_metadata.hpp) for the launcher and exits. With --leg-bus and --log it
// also logs every frame it hears on the leg buses on the log-only channel CAN_FRAME (docs/legbus.md "The frame log").
#include <cerrno>
#include <cmath>
#include <chrono>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "asv/cli.hpp"
#include "asv/legbus/bus.hpp"
#include "asv/legbus/leg_bus_plan.hpp"
#include "asv/recorder_node.hpp"
#include "asv/run_metadata.hpp"
#include "asv/version.hpp"

namespace {

bool read_file(const std::string& path, std::string& text) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return false;
  std::ostringstream s;
  s << f.rdbuf();
  text = s.str();
  return !f.bad();
}

// --run-metadata TRACE: TRACE.json from the launcher's run info and the recorder's summary.
// 0: written; 1: it cannot be written; 2: bad input (named).
int write_metadata(const std::string& me, const std::string& trace, const std::string& info_path,
                   const std::string& summary_path) {
  if (info_path.empty()) {
    asv::log_line(me, "--run-metadata needs --run-info FILE (the launcher's part of the metadata)");
    return 2;
  }
  std::string text;
  if (!read_file(info_path, text)) {
    asv::log_line(me, "--run-info " + info_path + ": cannot read the file: " + std::strerror(errno));
    return 2;
  }
  asv::RunMetadata m;
  try {
    m = asv::run_info_from_json(text, info_path);
  } catch (const std::exception& e) {
    asv::log_line(me, std::string("--run-info ") + e.what());
    return 2;
  }
  m.version = asv::git_version();
  if (!summary_path.empty()) {
    std::string st;
    if (!read_file(summary_path, st)) {
      asv::log_line(me, "--summary-from " + summary_path + ": cannot read the file: " + std::strerror(errno));
      return 2;
    }
    const nlohmann::json j = nlohmann::json::parse(st, nullptr, false);
    if (!j.is_object()) {
      asv::log_line(me, "--summary-from " + summary_path +
                            ": not a run summary (expected the JSON object asv_recorder --summary-json writes)");
      return 2;
    }
    m.summary = j;
  }
  const std::string out = asv::run_metadata_path(trace);
  try {
    asv::write_run_metadata(out, m);
  } catch (const std::exception& e) {
    asv::log_line(me, e.what());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace asv;
  CLI::App app{"ASV recorder: trace CSV, LCM event log, run summary", "asv_recorder"};
  CommonOptions common{kDefaultLcmUrl, "recorder"};
  add_common_options(app, common);
  RecorderOptions ro;
  bool no_ack = false;
  std::string summary_path;
  app.add_option("--trace", ro.trace_path, "write the trace CSV here");
  app.add_option("--log", ro.log_path,
                 "write an LCM event log of every message here (with --leg-bus also every frame on the leg buses, "
                 "channel CAN_FRAME)");
  app.add_flag("--no-ack", no_ack, "realtime: no TICK_ACK; a row per BODY_STATE, with the newest state of late legs");
  app.add_option("--summary-json", summary_path, "write the run summary as JSON here at exit");
  std::string plant = "kinematic";
  app.add_option("--plant", plant,
                 "mujoco: the vehicle runs the physical plant; the trace gets its plant group from PLANT_STATE "
                 "(docs/trace_format.md)")
      ->check(CLI::IsMember({"kinematic", "mujoco"}))
      ->capture_default_str();
  app.add_flag("--dynamics", ro.dynamics,
               "the supervisor publishes DYNAMICS (--dynamics): the trace's dyn group and the summary's dynamics "
               "figures (docs/trace_format.md, docs/dynamics.md)");
  app.add_flag("--law-group", ro.law_group,
               "a law other than the listing's is on: the trace's law group and the summary's laws' figures, from "
               "LAW_STATE (docs/trace_format.md)");
  legbus::LegBusOptions bus_opt;  // with --log: the frames of these buses go into the log
  legbus::add_leg_bus_options(app, bus_opt);
  std::string metadata_trace, run_info, summary_from;
  app.add_option("--run-metadata", metadata_trace,
                 "only write TRACE.json, the run metadata of the trace TRACE (no LCM), from --run-info and "
                 "--summary-from, and exit");
  app.add_option("--run-info", run_info,
                 "--run-metadata: the launcher's part, a JSON object: program, transport, clock, scenario, options, "
                 "complete [, supervisor_stats, launcher_faults]");
  app.add_option("--summary-from", summary_from,
                 "--run-metadata: the run summary a recorder wrote with --summary-json (without: summary null)");
  if (int rc = parse_command_line(app, argc, argv); rc >= 0) return rc;
  if (!metadata_trace.empty()) {
    if (!ro.trace_path.empty() || !ro.log_path.empty() || !summary_path.empty()) {
      log_line(common.name, "--run-metadata writes the metadata only: it takes no --trace, --log or --summary-json");
      return 2;
    }
    return write_metadata(common.name, metadata_trace, run_info, summary_from);
  }
  if (!run_info.empty() || !summary_from.empty()) {
    log_line(common.name, "--run-info and --summary-from go with --run-metadata TRACE");
    return 2;
  }
  ro.name = common.name;
  ro.acknowledge = !no_ack;
  ro.lockstep = !no_ack;
  ro.leg_bus = bus_opt.on();     // the trace's bus group, from LEG_ACTUATORS_1..6 (docs/trace_format.md)
  ro.plant = plant == "mujoco";  // the trace's plant group, from PLANT_STATE (docs/trace_format.md)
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
  // the leg buses, only listened to (the frame log): their frames go into the log, not onto LCM
  legbus::OpenedLegBuses buses;
  if (bus_opt.on() && !ro.log_path.empty())
    if (int rc = legbus::open_leg_buses(bus_opt, legbus::Endpoints::kEachBus, 0, me, "frame log of leg bus", buses);
        rc != 0)
      return rc;
  std::vector<legbus::Delivery> arrived;
  auto log_frames = [&] {
    for (std::size_t b = 0; b < buses.endpoints.size(); ++b) {
      arrived.clear();
      buses.endpoints[b]->receive(arrived);
      const std::string bus_name = buses.plan.name(buses.bus[b]);
      for (const auto& d : arrived)  // the kernel's receive time: the wall clock of the other events
        rec->log_frame(make_can_frame_record(bus_name, std::llround(d.time * 1e6), d.frame.id, d.frame.extended,
                                             d.frame.remote, d.frame.dlc, d.frame.data.data()));
    }
  };
  HeartbeatPublisher hb(lcm, me, &rec->counters());
  const auto t0 = std::chrono::steady_clock::now();
  // the flush policy (docs/reliability.md "Recordings that survive"): every 0.5 s of wall clock the
  // trace and the log go to the kernel, so a killed recorder loses at most the last 0.5 s
  constexpr int64_t kFlushEveryUs = 500000;
  int64_t last_flush_us = monotonic_us();
  const bool ok = run_loop(
      lcm,
      [&](int64_t now) {
        if (now - last_flush_us >= kFlushEveryUs) {
          rec->flush();
          last_flush_us = now;
        }
        log_frames();
        hb.set_tick(rec->rows());
        hb.poll(now);
      },
      [] { return int64_t{0}; }, [&] { return rec->run_finished(); });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  hb.set_state(heartbeat_t::STATE_STOPPING);
  hb.publish_now();
  log_frames();  // what is still in the sockets
  int status = ok ? 0 : 1;
  try {
    rec->close();
  } catch (const std::exception& e) {
    log_line(me, e.what());
    status = 1;
  }
  std::cout << rec->summary().text(wall);
  if (!ro.trace_path.empty()) std::cout << "  trace: " << ro.trace_path << " (" << rec->rows() << " rows)\n";
  if (!ro.log_path.empty())
    std::cout << "  log: " << ro.log_path << " (" << rec->logged() << " messages"
              << (buses.endpoints.empty() ? std::string() : ", " + std::to_string(rec->frames_logged()) + " CAN frames")
              << ")\n";
  for (std::size_t b = 0; b < buses.endpoints.size(); ++b)
    log_line(me, "leg bus " + buses.plan.name(buses.bus[b]) + ": " + buses.endpoints[b]->counters().to_json());
  if (!summary_path.empty()) {
    std::ofstream f(summary_path);
    f << rec->summary().json() << "\n";
  }
  log_line(me, std::string(rec->run_finished() ? "run finished" : "stopped") + ": " + std::to_string(rec->rows()) +
                   " rows, " + std::to_string(rec->rows_with_late_legs()) + " with a late leg state");
  return status;
}
