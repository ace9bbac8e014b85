// The leg bus's timing model (docs/legbus.md, "Timing model").
#include "asv/legbus/timing.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numeric>

#include "asv/legbus/can_frame.hpp"
#include "asv/legbus/canopen.hpp"

namespace asv::legbus::timing {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxIterations = 100000;

// ceil(a / b) for times in s: a quotient within 1e-9 of an integer is that integer, so that a release exactly one
// period later (the critical instant's arithmetic: 1350 us / 450 us) does not count one instance more by rounding.
double ceil_div(double a, double b) { return std::ceil(a / b - 1e-9); }

// arbitration order: the base identifier first; an 11-bit frame wins against a 29-bit one with the same base
// (its RTR bit is dominant where the other has SRR recessive), then the 18 extension bits
uint64_t priority_key(const Stream& s) {
  if (!s.extended) return static_cast<uint64_t>(s.id & kStandardIdMask) << 20;
  const uint64_t base = (s.id >> 18) & kStandardIdMask;
  return (base << 20) | (1u << 19) | (s.id & 0x3FFFF);
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string hex_id(uint32_t id) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%03X", static_cast<unsigned>(id));
  return buf;
}

std::string us(double s) { return std::isfinite(s) ? fmt("%.1f", s * 1e6) : "inf"; }

std::string seconds(double s) {
  if (!std::isfinite(s)) return "inf";
  if (s >= 1.0) return fmt("%.3g s", s);
  if (s >= 1e-3) return fmt("%.4g ms", s * 1e3);
  return fmt("%.4g us", s * 1e6);
}

}  // namespace

const char* topology_name(Topology t) { return t == Topology::kShared ? "shared" : "per-leg"; }

double bus_load(const std::vector<Stream>& streams, double bitrate) {
  double u = 0;
  for (const Stream& s : streams) u += worst_case_frame_bits(s.dlc, s.extended) / bitrate / s.period;
  return u;
}

std::vector<Response> response_times(const std::vector<Stream>& streams, double bitrate) {
  const size_t n = streams.size();
  const double tau = 1.0 / bitrate;
  std::vector<Response> out(n);
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return priority_key(streams[a]) < priority_key(streams[b]); });
  std::vector<double> C(n);
  for (size_t i = 0; i < n; ++i) {
    out[i].bits = worst_case_frame_bits(streams[i].dlc, streams[i].extended);
    C[i] = out[i].bits * tau;
    out[i].C = C[i];
  }
  for (size_t r = 0; r < n; ++r) {
    const size_t m = order[r];
    const Stream& sm = streams[m];
    Response& res = out[m];
    // B_m: the longest lower-priority frame (eq. 3)
    double B = 0;
    for (size_t q = r + 1; q < n; ++q) B = std::max(B, C[order[q]]);
    res.B = B;
    // level-m utilisation: a busy period that never ends has no bound
    double u = 0;
    for (size_t q = 0; q <= r; ++q) u += C[order[q]] / streams[order[q]].period;
    if (u >= 1.0) {
      res.busy_period = res.R = kInf;
      res.meets_deadline = false;
      continue;
    }
    // the level-m busy period t_m (eq. 6): B_m + sum over hep(m) of ceil((t + J_k) / T_k) C_k
    double t = C[m];
    for (int it = 0; it < kMaxIterations; ++it) {
      double next = B;
      for (size_t q = 0; q <= r; ++q) {
        const Stream& sk = streams[order[q]];
        next += ceil_div(t + sk.jitter, sk.period) * C[order[q]];
      }
      if (next == t) break;
      t = next;
    }
    res.busy_period = t;
    const int Q = std::max(1, static_cast<int>(ceil_div(t + sm.jitter, sm.period)));
    res.instances = Q;
    // each instance q of the busy period (eqs. 7-9): the queuing delay w_m(q), then R_m(q)
    double R = 0;
    for (int q = 0; q < Q; ++q) {
      double w = B + q * C[m];
      for (int it = 0; it < kMaxIterations; ++it) {
        double next = B + q * C[m];
        for (size_t h = 0; h < r; ++h) {
          const Stream& sk = streams[order[h]];
          next += ceil_div(w + sk.jitter + tau, sk.period) * C[order[h]];
        }
        if (next == w) break;
        w = next;
      }
      R = std::max(R, sm.jitter + w - q * sm.period + C[m]);
    }
    res.R = R;
    res.meets_deadline = R <= sm.deadline;
  }
  return out;
}

std::string validate(const Config& c) {
  if (!(c.bitrate > 0) || c.bitrate > 1e6)
    return "bitrate " + fmt("%g", c.bitrate) + " bit/s: classic CAN takes more than 0 and at most 1 Mbit/s";
  if (!(c.tick_rate > 0) || !std::isfinite(c.tick_rate))
    return "tick rate " + fmt("%g", c.tick_rate) + " Hz: must be > 0";
  if (!(c.sync_offset > 0 && c.sync_offset < 1))
    return "SYNC offset " + fmt("%g", c.sync_offset) + ": a fraction of the tick, strictly between 0 and 1";
  if (!(c.load_period > 0)) return "load period " + fmt("%g", c.load_period) + " s: must be > 0";
  if (!(c.heartbeat_period > 0)) return "heartbeat period " + fmt("%g", c.heartbeat_period) + " s: must be > 0";
  if (!(c.max_load > 0 && c.max_load <= 1)) return "load limit " + fmt("%g", c.max_load) + ": must be in (0, 1]";
  if (c.include_events && !(c.event_interval > 0))
    return "event interval " + fmt("%g", c.event_interval) + " s: must be > 0";
  return "";
}

std::vector<Stream> bus_streams(const Config& c, const std::vector<int>& legs) {
  const double T = 1.0 / c.tick_rate;
  const double O = c.sync_offset * T;
  const double load_ticks = std::max(1.0, std::round(c.load_period / T));
  const double T_load = load_ticks * T;
  std::vector<Stream> s;
  if (c.include_events) {
    const double E = c.event_interval;
    s.push_back({"NMT", kNmtId, false, 2, E, 0, T, 0, "sporadic", "one tick"});
    for (int leg : legs) {
      s.push_back({"EMCY_Actuator" + std::to_string(leg), emcy_id(actuator_node(leg)), false, 8, E, 0, E, 0, "sporadic",
                   "inhibit time"});
      s.push_back({"EMCY_LegController" + std::to_string(leg), emcy_id(leg_controller_node(leg)), false, 8, E, 0, E, 0,
                   "sporadic", "inhibit time"});
    }
  }
  s.push_back({"SYNC", kSyncId, false, 0, T, 0, T - O, O, "SYNC offset", "tick end"});
  for (int leg : legs) {
    const std::string n = std::to_string(leg);
    s.push_back({"Feedback_" + n, feedback_id(leg), false, 8, T, 0, T - O, O, "at SYNC", "tick end"});
  }
  for (int leg : legs) {
    const std::string n = std::to_string(leg);
    s.push_back({"Setpoint_" + n, setpoint_id(leg), false, 8, T, 0, O, 0, "tick start", "before SYNC"});
  }
  for (int leg : legs) {
    const std::string n = std::to_string(leg);
    s.push_back({"Load_" + n, load_id(leg), false, 8, T_load, 0, T_load, O,
                 "at SYNC, every " + fmt("%.0f", load_ticks) + " ticks", "next load frame"});
  }
  for (int leg : legs) {
    const std::string n = std::to_string(leg);
    s.push_back({"Heartbeat_Actuator" + n, heartbeat_id(actuator_node(leg)), false, 1, c.heartbeat_period, 0,
                 c.heartbeat_period, 0, "own timer", "next heartbeat"});
  }
  for (int leg : legs) {
    const std::string n = std::to_string(leg);
    s.push_back({"Heartbeat_LegController" + n, heartbeat_id(leg_controller_node(leg)), false, 1, c.heartbeat_period, 0,
                 c.heartbeat_period, 0, "own timer", "next heartbeat"});
  }
  return s;
}

Report analyse(const Config& c) {
  Report rep;
  rep.config = c;
  const std::string bad = validate(c);
  if (!bad.empty()) {
    rep.refusal = "leg bus timing: " + bad;
    return rep;
  }
  std::vector<std::pair<std::string, std::vector<int>>> buses;
  if (c.topology == Topology::kShared) {
    buses.push_back({"shared", {1, 2, 3, 4, 5, 6}});
  } else {
    for (int leg = 1; leg <= kLegs; ++leg) buses.push_back({"leg" + std::to_string(leg), {leg}});
  }
  std::vector<std::string> problems;
  int misses = 0;
  for (auto& [name, legs] : buses) {
    Bus bus;
    bus.name = name;
    bus.legs = legs;
    const std::vector<Stream> streams = bus_streams(c, legs);
    const std::vector<Response> resp = response_times(streams, c.bitrate);
    for (size_t i = 0; i < streams.size(); ++i) bus.frames.push_back({streams[i], resp[i]});
    std::sort(bus.frames.begin(), bus.frames.end(),
              [](const FrameRow& a, const FrameRow& b) { return priority_key(a.stream) < priority_key(b.stream); });
    bus.load = bus_load(streams, c.bitrate);
    bus.meets_deadlines = true;
    if (bus.load > c.max_load)
      problems.push_back("bus " + name + ": load " + fmt("%.1f", bus.load * 100) + " % > " +
                         fmt("%.0f", c.max_load * 100) + " %");
    for (const FrameRow& f : bus.frames) {
      if (f.response.meets_deadline) continue;
      bus.meets_deadlines = false;
      if (++misses <= 4)
        problems.push_back("bus " + name + ": " + f.stream.name + " (" + hex_id(f.stream.id) +
                           ") worst-case response " + seconds(f.response.R) + " > deadline " +
                           seconds(f.stream.deadline) + " (" + f.stream.deadline_rule + ")");
    }
    rep.buses.push_back(std::move(bus));
  }
  if (misses > 4) problems.push_back(std::to_string(misses - 4) + " more frames miss their deadline");
  rep.accepted = problems.empty();
  if (!rep.accepted) {
    rep.refusal = std::string("leg bus refused (topology ") + topology_name(c.topology) + ", " +
                  format_bitrate(c.bitrate) + ", " + fmt("%g", c.tick_rate) + " Hz tick, SYNC at " +
                  fmt("%g", c.sync_offset * 100) + " % of the tick" + (c.include_events ? ", with NMT and EMCY" : "") +
                  "): ";
    for (size_t i = 0; i < problems.size(); ++i) rep.refusal += (i ? "; " : "") + problems[i];
  }
  return rep;
}

std::string format_table(const Report& rep) {
  const Config& c = rep.config;
  std::string out;
  out += std::string("leg bus timing: topology ") + topology_name(c.topology) + ", " + format_bitrate(c.bitrate) +
         " (" + fmt("%g", 1e6 / c.bitrate) + " us/bit), tick " + fmt("%g", c.tick_rate) + " Hz (" +
         seconds(1.0 / c.tick_rate) + "), SYNC at " + seconds(c.sync_offset / c.tick_rate) +
         (c.include_events ? ", with NMT and EMCY every " + seconds(c.event_interval) : "") + "\n";
  char line[256];
  for (const Bus& bus : rep.buses) {
    out += "bus " + bus.name + ": load " + fmt("%.2f", bus.load * 100) + " % (limit " + fmt("%.0f", c.max_load * 100) +
           " %), " + (bus.load <= c.max_load && bus.meets_deadlines ? "accepted" : "refused") + "\n";
    std::snprintf(line, sizeof line, "  %-26s %-5s %3s %4s %10s %-25s %-16s %8s %8s %9s %9s %s\n", "frame", "id", "dlc",
                  "bits", "period", "release", "deadline", "C[us]", "B[us]", "R[us]", "D[us]", "ok");
    out += line;
    for (const FrameRow& f : bus.frames) {
      const std::string id = hex_id(f.stream.id);
      std::snprintf(line, sizeof line, "  %-26s %-5s %3d %4d %10s %-25s %-16s %8s %8s %9s %9s %s\n",
                    f.stream.name.c_str(), id.c_str(), f.stream.dlc, f.response.bits, seconds(f.stream.period).c_str(),
                    f.stream.release_rule.c_str(), f.stream.deadline_rule.c_str(), us(f.response.C).c_str(),
                    us(f.response.B).c_str(), us(f.response.R).c_str(), us(f.stream.deadline).c_str(),
                    f.response.meets_deadline ? "yes" : "NO");
      out += line;
    }
  }
  out += rep.accepted ? std::string("accepted\n") : rep.refusal + "\n";
  return out;
}

bool parse_topology(const std::string& s, Topology& out, std::string& error) {
  if (s == "shared") {
    out = Topology::kShared;
    return true;
  }
  if (s == "per-leg") {
    out = Topology::kPerLeg;
    return true;
  }
  error = "topology '" + s + "': expected 'shared' (one bus for all legs) or 'per-leg' (one bus per leg)";
  return false;
}

bool parse_bitrate(const std::string& s, double& out, std::string& error) {
  error = "bitrate '" + s + "': expected bits per second, e.g. 500k, 1M or 250000 (at most 1M, classic CAN)";
  if (s.empty()) return false;
  double mult = 1;
  std::string digits = s;
  const char last = s.back();
  if (last == 'k' || last == 'K') {
    mult = 1e3;
    digits.pop_back();
  } else if (last == 'M' || last == 'm') {
    mult = 1e6;
    digits.pop_back();
  }
  if (digits.empty() || digits.find_first_not_of("0123456789.") != std::string::npos) return false;
  char* end = nullptr;
  const double v = std::strtod(digits.c_str(), &end);
  if (end == digits.c_str() || *end != '\0') return false;
  const double b = v * mult;
  if (!(b > 0) || b > 1e6) return false;
  out = b;
  error.clear();
  return true;
}

std::string format_bitrate(double b) {
  if (b >= 1e6 && std::fmod(b, 1e6) == 0) return fmt("%g Mbit/s", b / 1e6);
  if (b >= 1e3 && std::fmod(b, 1e3) == 0) return fmt("%g kbit/s", b / 1e3);
  return fmt("%g bit/s", b);
}

}  // namespace asv::legbus::timing
