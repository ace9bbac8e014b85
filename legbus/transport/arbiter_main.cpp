// asv_can_arbiter: a udp leg bus with the timing of a real CAN bus (docs/legbus-transports.md "The
// arbiter"). Nodes send to GROUP:APORT (the spec's arbiter port, PORT + 16 by default); the arbiter
// puts the frames on GROUP:PORT in arbitration order at the bitrate. Runs until SIGINT/SIGTERM (or
// --duration), then prints its counters as one JSON object on stdout and exits 0.
#include <cstdio>
#include <stdexcept>

#include "asv/cli.hpp"
#include "asv/legbus/arbiter.hpp"
#include "asv/legbus/bus_spec.hpp"
#include "asv/process.hpp"

int main(int argc, char** argv) {
  using namespace asv::legbus;
  CLI::App app{"ASV leg bus arbiter: frames from the nodes onto a udp bus in CAN arbitration order at the bitrate",
               "asv_can_arbiter"};
  std::string spec_text = "udp", bitrate_text = "1M";
  std::size_t queue = 1024;
  double report_every = 0, duration = 0;
  app.add_option("--bus", spec_text, "udp bus spec; without ?arbiter the input is PORT + 16")->capture_default_str();
  app.add_option("--bitrate", bitrate_text, "bit rate: 500k, 1M, ... (10k .. 1M)")->capture_default_str();
  app.add_option("--queue", queue, "frames that may wait for the bus; more are dropped and counted")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 20))
      ->capture_default_str();
  app.add_option("--report-every", report_every, "print the counters (JSON) every S seconds (0: only at the end)")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--duration", duration, "stop after S seconds (0: at SIGINT/SIGTERM)")->check(CLI::Range(0.0, 1e6));
  asv::add_version_flag(app);
  if (int rc = asv::parse_command_line(app, argc, argv); rc >= 0) return rc;
  BusSpec spec;
  Arbiter::Options opt;
  opt.queue_capacity = queue;
  try {
    spec = parse_bus_spec(spec_text);
    if (spec.kind != BusSpec::Kind::Udp) throw BusSpecError("--bus " + spec_text + ": the arbiter serves udp buses");
    if (!spec.arbiter_port) spec = parse_bus_spec(spec.canonical() + (spec.ttl ? "&" : "?") + "arbiter");
    opt.bitrate = parse_bitrate(bitrate_text);
  } catch (const BusSpecError& e) {
    std::fprintf(stderr, "asv_can_arbiter: %s\n", e.what());
    return 2;
  }
  asv::install_stop_signals();
  try {
    Arbiter arbiter(spec, opt);
    std::fprintf(stderr, "asv_can_arbiter: input %s:%u -> bus %s at %.0f bit/s, queue %zu\n", spec.group.c_str(),
                 *spec.arbiter_port, spec.canonical().c_str(), opt.bitrate, queue);
    const double t0 = wall_time();
    double next_report = t0 + report_every;
    arbiter.run([&] {
      const double now = wall_time();
      if (report_every > 0 && now >= next_report) {
        std::printf("%s\n", arbiter.counters_json().c_str());
        std::fflush(stdout);
        next_report += report_every;
      }
      return asv::stop_requested() || (duration > 0 && now - t0 >= duration);
    });
    std::printf("%s\n", arbiter.counters_json().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "asv_can_arbiter: %s\n", e.what());
    return 1;
  }
  return 0;
}
