// asv_legbus_timing: the leg bus's timing table (docs/legbus.md, "Timing model"): every frame of every bus with its
// period, release, deadline, worst-case length and response time, each bus's load, and whether the configuration is
// accepted. Exit status 0 accepted, 1 refused (the table is printed either way), 2 bad usage.
#include <cstdio>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "asv/legbus/timing.hpp"

using namespace asv::legbus::timing;

namespace {

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json to_json(const Report& r) {
  nlohmann::json j;
  j["topology"] = topology_name(r.config.topology);
  j["bitrate"] = r.config.bitrate;
  j["tick_rate"] = r.config.tick_rate;
  j["sync_offset"] = r.config.sync_offset * (1.0 / r.config.tick_rate);
  j["max_load"] = r.config.max_load;
  j["include_events"] = r.config.include_events;
  j["accepted"] = r.accepted;
  j["refusal"] = r.refusal;
  j["buses"] = nlohmann::json::array();
  for (const Bus& b : r.buses) {
    nlohmann::json jb;
    jb["name"] = b.name;
    jb["legs"] = b.legs;
    jb["load"] = b.load;
    jb["meets_deadlines"] = b.meets_deadlines;
    jb["frames"] = nlohmann::json::array();
    for (const FrameRow& f : b.frames) {
      jb["frames"].push_back({{"name", f.stream.name},
                              {"id", f.stream.id},
                              {"dlc", f.stream.dlc},
                              {"bits", f.response.bits},
                              {"period", f.stream.period},
                              {"release", f.stream.release},
                              {"release_rule", f.stream.release_rule},
                              {"jitter", f.stream.jitter},
                              {"deadline", f.stream.deadline},
                              {"deadline_rule", f.stream.deadline_rule},
                              {"C", f.response.C},
                              {"B", f.response.B},
                              {"busy_period", num(f.response.busy_period)},
                              {"instances", f.response.instances},
                              {"R", num(f.response.R)},
                              {"meets_deadline", f.response.meets_deadline}});
    }
    j["buses"].push_back(jb);
  }
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The leg bus's timing model: load and worst-case response time of every frame (docs/legbus.md)",
               "asv_legbus_timing"};
  std::string topology = "shared", bitrate = "1M";
  Config c;
  bool json = false;
  app.add_option("--topology", topology, "shared (one bus for all legs) or per-leg (one bus per leg)")
      ->capture_default_str();
  app.add_option("--bitrate", bitrate, "bit/s: 500k or 1M (any value up to 1M)")->capture_default_str();
  app.add_option("--rate", c.tick_rate, "tick rate [Hz]")->capture_default_str();
  app.add_option("--sync-offset", c.sync_offset, "SYNC release as a fraction of the tick")->capture_default_str();
  app.add_option("--load-period", c.load_period, "period of the load frames [s]")->capture_default_str();
  app.add_option("--heartbeat-period", c.heartbeat_period, "heartbeat producer time [s]")->capture_default_str();
  app.add_option("--max-load", c.max_load, "refuse a bus loaded above this fraction")->capture_default_str();
  app.add_flag("--with-events", c.include_events, "include NMT and EMCY frames as sporadic streams");
  app.add_option("--event-interval", c.event_interval, "minimum interval of NMT and of each node's EMCY [s]")
      ->capture_default_str();
  app.add_flag("--json", json, "print the report as JSON (times in s)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  std::string err;
  if (!parse_topology(topology, c.topology, err) || !parse_bitrate(bitrate, c.bitrate, err)) {
    std::fprintf(stderr, "asv_legbus_timing: %s\n", err.c_str());
    return 2;
  }
  if (const std::string bad = validate(c); !bad.empty()) {
    std::fprintf(stderr, "asv_legbus_timing: %s\n", bad.c_str());
    return 2;
  }
  const Report r = analyse(c);
  if (json)
    std::cout << to_json(r).dump(1) << "\n";
  else
    std::cout << format_table(r);
  return r.accepted ? 0 : 1;
}
