// asv_can_peer: one node on a leg bus, for tests and benchmarks (docs/legbus-transports.md). Sends
// frames given in can-utils' cansend notation (--send 123#DEADBEEF, 1F334455#00 extended, 123#R
// remote), --count times at --rate frames/s (--burst: the list back to back --rate times a second),
// and receives for --receive-for seconds or until --expect frames. Writes JSON lines on stdout:
// {"event":"ready"} once the bus is open, one {"event":"frame",...} per frame received (unless
// --quiet), and at the end {"event":"done","counters":{...},"latency":{...}} (latency = delivery -
// the sender's timestamp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "asv/cli.hpp"
#include "asv/legbus/bus.hpp"
#include "asv/legbus/udp_bus.hpp"
#include "asv/process.hpp"

namespace {

using asv::legbus::CanFrame;

// can-utils' cansend notation.
CanFrame parse_cansend(const std::string& s) {
  const auto hash = s.find('#');
  auto bad = [&](const std::string& why) {
    return std::invalid_argument("--send \"" + s + "\": " + why +
                                 " (accepted: ID#HEXDATA with a 3-digit standard or 8-digit extended hex ID, "
                                 "up to 8 data bytes, or ID#R for a remote frame)");
  };
  if (hash == std::string::npos) throw bad("no '#'");
  const std::string id = s.substr(0, hash), data = s.substr(hash + 1);
  if (id.size() != 3 && id.size() != 8) throw bad("the ID has " + std::to_string(id.size()) + " hex digits");
  CanFrame f;
  f.extended = id.size() == 8;
  std::size_t used = 0;
  unsigned long v = 0;
  try {
    v = std::stoul(id, &used, 16);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != id.size()) throw bad("the ID is not hexadecimal");
  f.id = static_cast<uint32_t>(v);
  if (!asv::legbus::valid_frame(f)) throw bad("the ID is beyond its 11 or 29 bits");
  if (data == "R" || data == "r") {
    f.remote = true;
    return f;
  }
  if (data.size() % 2 || data.size() > 16) throw bad("the data must be 0..8 bytes as hex pairs");
  for (std::size_t i = 0; i < data.size(); i += 2) {
    const std::string byte = data.substr(i, 2);
    if (!std::isxdigit(static_cast<unsigned char>(byte[0])) || !std::isxdigit(static_cast<unsigned char>(byte[1])))
      throw bad("the data is not hexadecimal");
    f.data[i / 2] = static_cast<uint8_t>(std::stoul(byte, nullptr, 16));
  }
  f.dlc = static_cast<uint8_t>(data.size() / 2);
  return f;
}

std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

double percentile(std::vector<double>& v, double p) {
  if (v.empty()) return NAN;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(p * v.size())) - (p > 0 ? 1 : 0));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

}  // namespace

int main(int argc, char** argv) {
  using namespace asv::legbus;
  CLI::App app{"ASV leg bus peer: send and receive frames on a udp or socketcan bus (tests, benchmarks)",
               "asv_can_peer"};
  std::string spec_text = "udp";
  std::vector<std::string> sends;
  long count = 1;
  double rate = 0, receive_for = 0, delay = 0;
  long expect = 0;
  bool quiet = false, burst = false;
  app.add_option("--bus", spec_text, "bus spec (docs/legbus-transports.md)")->capture_default_str();
  app.add_option("--send", sends, "a frame to send, as cansend writes it: 123#DEADBEEF, 1F334455#00, 123#R");
  app.add_option("--count", count, "send the --send list this many times")->check(CLI::Range(1L, 100000000L));
  app.add_option("--rate", rate, "frames per second (0: as fast as the socket takes them)")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--delay", delay, "seconds to wait after opening before the first send")->check(CLI::Range(0.0, 60.0));
  app.add_option("--receive-for", receive_for, "receive for S seconds after the last send")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--expect", expect, "stop receiving after N frames")->check(CLI::Range(0L, 100000000L));
  app.add_flag("--quiet", quiet, "no line per received frame");
  app.add_flag("--burst", burst, "send the whole --send list back to back, --rate times a second (a tick's frames)");
  asv::add_version_flag(app);
  if (int rc = asv::parse_command_line(app, argc, argv); rc >= 0) return rc;
  std::vector<CanFrame> frames;
  BusSpec spec;
  try {
    spec = parse_bus_spec(spec_text);
    for (const auto& s : sends) frames.push_back(parse_cansend(s));
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "asv_can_peer: %s\n", e.what());
    return 2;
  }
  asv::install_stop_signals();
  std::unique_ptr<Bus> bus;
  try {
    bus = open_bus(spec);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "asv_can_peer: %s\n", e.what());
    return 1;
  }
  std::printf("{\"event\":\"ready\",\"bus\":\"%s\"}\n", spec.canonical().c_str());
  std::fflush(stdout);
  if (delay > 0) std::this_thread::sleep_for(std::chrono::duration<double>(delay));
  std::vector<Delivery> got;
  std::vector<double> latencies;
  auto drain = [&] {
    got.clear();
    bus->receive(got);
    for (const Delivery& d : got) {
      if (std::isfinite(d.sent_time)) latencies.push_back(d.time - d.sent_time);
      if (quiet) continue;
      char data[17] = "";
      for (int i = 0; i < (d.frame.remote ? 0 : d.frame.dlc); ++i)
        std::snprintf(data + 2 * i, 3, "%02x", d.frame.data[i]);
      std::printf(
          "{\"event\":\"frame\",\"id\":%u,\"extended\":%s,\"remote\":%s,\"dlc\":%u,\"data\":\"%s\",\"time\":%.9f,"
          "\"sent_time\":%s}\n",
          d.frame.id, d.frame.extended ? "true" : "false", d.frame.remote ? "true" : "false", d.frame.dlc, data, d.time,
          number(d.sent_time).c_str());
    }
  };
  const long total = frames.empty() ? 0 : count * static_cast<long>(frames.size());
  const long per_due = burst ? static_cast<long>(frames.size()) : 1;  // frames released together
  const double t0 = wall_time();
  for (long i = 0; i < total && !asv::stop_requested(); ++i) {
    if (rate > 0 && i % per_due == 0) {
      const double due = t0 + static_cast<double>(i / per_due) / rate;
      while (wall_time() < due) {
        if (bus->wait(std::min(0.002, due - wall_time()))) drain();
      }
    }
    const auto full = [&] { return bus->counters().refused[static_cast<std::size_t>(Refuse::QueueFull)]; };
    for (uint64_t before = full(); !bus->send(frames[static_cast<std::size_t>(i) % frames.size()]); before = full()) {
      if (full() == before || asv::stop_requested()) break;  // refused for another reason: counted, go on
      bus->wait(0.0005);                                     // the socket's send queue is full: wait, then retry
      drain();
    }
    if (i % 64 == 0) drain();
  }
  const double end = wall_time() + receive_for;
  while (!asv::stop_requested() && (expect <= 0 || bus->counters().received < static_cast<uint64_t>(expect))) {
    const double left = end - wall_time();
    if (left <= 0) break;
    if (bus->wait(std::min(left, 0.05))) drain();
  }
  drain();
  std::vector<double> l = latencies;
  const double mx = l.empty() ? NAN : *std::max_element(l.begin(), l.end());
  std::printf("{\"event\":\"done\",\"counters\":%s,\"latency\":{\"frames\":%zu,\"p50\":%s,\"p99\":%s,\"max\":%s}}\n",
              bus->counters().to_json().c_str(), l.size(), number(percentile(l, 0.5)).c_str(),
              number(percentile(l, 0.99)).c_str(), number(mx).c_str());
  return 0;
}
