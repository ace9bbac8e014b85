// The leg bus's timing model (docs/legbus.md, "Timing model"): the frames on each bus with their period, release,
// deadline and worst-case length; each bus's load; each frame's worst-case response time by the CAN
// schedulability analysis of Davis, Burns, Bril and Lukkien (2007, "Controller Area Network (CAN) schedulability
// analysis: refuted, revisited and revised", section 4: non-preemptive fixed priority, blocking by one
// lower-priority frame, the busy-period iteration over every instance); and the check that refuses a configuration.
// Pure: times in s, bitrates in bit/s.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace asv::legbus::timing {

enum class Topology { kShared, kPerLeg };  // one bus for all six legs, or one bus per leg
const char* topology_name(Topology t);     // "shared", "per-leg"

struct Config {
  Topology topology = Topology::kShared;
  double bitrate = 1e6;           // bit/s (classic CAN: at most 1 Mbit/s)
  double tick_rate = 100.0;       // Hz
  double sync_offset = 0.5;       // SYNC released at this fraction of the tick (0 < f < 1)
  double load_period = 0.1;       // s, rounded to a whole number of ticks (at least one)
  double heartbeat_period = 0.1;  // s, every node's heartbeat producer time
  double max_load = 0.70;         // a bus above this is refused
  // Event frames (NMT, EMCY) are outside the analysis of normal operation (docs/legbus.md says why); with this set
  // they are in it as sporadic streams: one NMT command and one EMCY per node of the bus per event_interval.
  bool include_events = false;
  double event_interval = 0.1;  // s: the EMCY inhibit time (CiA 301 object 0x1015) and NMT's minimum interval
};

// One periodic (or sporadic, with a minimum inter-arrival time) stream of frames.
struct Stream {
  std::string name;
  uint32_t id = 0;
  bool extended = false;
  int dlc = 8;
  double period = 0;    // s (minimum inter-arrival time for a sporadic stream)
  double jitter = 0;    // s, release jitter
  double deadline = 0;  // s, relative to the release
  double release = 0;   // s, nominal release within the tick (informative: the analysis assumes a critical instant)
  std::string release_rule, deadline_rule;  // in words, for the table
};

struct Response {
  int bits = 0;            // worst_case_frame_bits(dlc, extended)
  double C = 0;            // s, transmission time
  double B = 0;            // s, blocking: the longest lower-priority frame
  double busy_period = 0;  // s, the level-m busy period t_m
  int instances = 0;       // Q_m, instances of the frame in that busy period
  double R = 0;            // s, worst-case response time (release to end of transmission); infinity if unbounded
  bool meets_deadline = false;
};

// Davis et al. (2007) eqs. 3-9 (with the revised multiple-instance test), streams in any order; priority by
// identifier (11-bit before a 29-bit one with the same base identifier). Identifiers must be distinct.
std::vector<Response> response_times(const std::vector<Stream>& streams, double bitrate);
double bus_load(const std::vector<Stream>& streams, double bitrate);  // sum of C / T

struct FrameRow {
  Stream stream;
  Response response;
};
struct Bus {
  std::string name;  // "shared" or "leg1".."leg6"
  std::vector<int> legs;
  std::vector<FrameRow> frames;  // in priority order
  double load = 0;
  bool meets_deadlines = false;
};
struct Report {
  Config config;
  std::vector<Bus> buses;
  bool accepted = false;
  std::string refusal;  // why not, with the figures; empty when accepted
};

// The cyclic frames of a bus carrying `legs` in normal operation: SYNC, feedback, setpoint, load, the heartbeats of
// the actuator nodes and of the leg controllers (docs/legbus.md says why NMT and EMCY are not among them unless
// config.include_events).
std::vector<Stream> bus_streams(const Config& config, const std::vector<int>& legs);
Report analyse(const Config& config);
std::string validate(const Config& config);  // "" or what is wrong with a parameter (analyse refuses it too)

// The table of a report (the runners and asv_legbus_timing print it).
std::string format_table(const Report& report);

// "shared" / "per-leg"; "500k", "1M", "250000"; an error message on failure
bool parse_topology(const std::string& s, Topology& out, std::string& error);
bool parse_bitrate(const std::string& s, double& out, std::string& error);
std::string format_bitrate(double bitrate);  // "500 kbit/s", "1 Mbit/s"

}  // namespace asv::legbus::timing
