// asv_can_arbiter: a udp leg bus with the timing of a real CAN bus (docs/legbus-transports.md "The
// arbiter"). Nodes send to GROUP:APORT (the spec's arbiter port, PORT + 16 by default); the arbiter
// puts the frames on GROUP:PORT in arbitration order at the bitrate. With --sync it is also the bus's
// SYNC producer (docs/legbus.md "In the process set"): it learns the tick from the E2E counters of the
// setpoints (the tick tag k mod 16) and sends one SYNC per tick. On a SocketCAN bus (--bus socketcan:IFACE, where
// the kernel has AF_CAN) the real bus arbitrates: the program is then only the SYNC node, which takes --sync.
// Runs until SIGINT/SIGTERM (or --duration), then prints its counters as one JSON object on stdout and exits 0.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <functional>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "asv/cli.hpp"
#include "asv/legbus/arbiter.hpp"
#include "asv/legbus/bus.hpp"
#include "asv/legbus/bus_spec.hpp"
#include "asv/legbus/canopen.hpp"
#include "asv/legbus/codec.hpp"
#include "asv/legbus/sync_master.hpp"
#include "asv/process.hpp"

namespace {
using namespace asv::legbus;

// The SYNC producer's own node as a Bus for SyncMaster: receive() gives the frames that were on the bus (a node
// sees a frame at the end of its transmission), send() puts a frame on the bus: through the arbiter on a udp bus,
// straight onto the interface on a SocketCAN bus (whose controller arbitrates).
class ArbiterNode final : public Bus {
 public:
  ArbiterNode(const BusSpec& spec, std::function<bool(const CanFrame&)> put) : Bus(spec), put_(std::move(put)) {}
  bool send(const CanFrame& f) override {
    if (!put_(f)) return false;
    ++counters_.sent;
    return true;
  }
  std::size_t receive(std::vector<Delivery>& out, std::size_t max = SIZE_MAX) override {
    std::size_t n = 0;
    while (!inbox_.empty() && n < max) out.push_back(inbox_.front()), inbox_.pop_front(), ++n;
    counters_.received += n;
    return n;
  }
  bool wait(double) override { return !inbox_.empty(); }
  void put(const CanFrame& f, double t) { inbox_.push_back(Delivery{f, t, t}); }
  void clear() { inbox_.clear(); }

 private:
  std::function<bool(const CanFrame&)> put_;
  std::deque<Delivery> inbox_;
};

// One SYNC per tick. A tick opens with the first setpoint (of the awaited legs) on the bus whose tick tag differs
// from the last tick's. Lockstep: SYNC as soon as every awaited leg's setpoint with that tag is in (SyncMaster), or
// `wait` s after the tick opened. Realtime: SYNC at `offset` s after the tick opened (the timing model's SYNC
// release, half the tick). A setpoint of the next tick while a tick is still open (its setpoints came late) gets
// one SYNC for both ticks at once: a second SYNC with nothing new to latch would make the boards count a missed
// setpoint and step their feedback counter past the controllers'. Realtime, a bus silent for kSilentTicks ticks
// after its last SYNC (every controller on it gone) gets one SYNC per tick period, as from a periodic producer,
// so that the boards' watchdog runs. Times: wall clock [s].
class TickSync {
 public:
  enum class Mode { kLockstep, kRealtime };
  TickSync(const BusSpec& spec, std::function<bool(const CanFrame&)> put, Mode mode, std::vector<int> legs, double wait,
           double tick, double offset)
      : node_(spec, std::move(put)),
        master_(&node_, legs),
        mode_(mode),
        legs_(std::move(legs)),
        wait_(wait),
        tick_(tick),
        offset_(offset) {}

  void on_frame(const CanFrame& f, double now) {
    const FrameInfo info = classify(f);
    if (info.kind == FrameKind::kSetpoint && std::find(legs_.begin(), legs_.end(), info.leg) != legs_.end()) {
      const auto sp = decode_setpoint(f);
      if (sp.ok() && (!last_tag_ || sp.value.counter != *last_tag_)) {
        last_tag_ = sp.value.counter;
        ++ticks_;
        if (open_) {  // the next tick's setpoint before this tick's SYNC: one SYNC for both, now
          ++merged_;
          sync(now);
          return;
        }
        open_ = true;
        opened_at_ = now;
        master_.begin_tick(*last_tag_);  // the tick number's tag is the counter itself
      }
      if (sp.ok() && open_ && sp.value.counter == *last_tag_) seen_ |= 1u << (info.leg - 1);
    }
    if (mode_ == Mode::kLockstep && open_) {
      node_.put(f, now);
      master_.service();
      if (master_.sent()) close(now);
    }
  }

  void poll(double now) {
    if (open_) {
      const double due = opened_at_ + (mode_ == Mode::kLockstep ? wait_ : offset_);
      if (now >= due) sync(now);
    } else if (mode_ == Mode::kRealtime && last_sync_ && now >= *last_sync_ + silent_after()) {
      node_.send(make_sync());  // silent bus: the periodic SYNC goes on
      ++silent_;
      last_sync_ = now - silent_after() + tick_;  // the next one a tick later while the silence lasts
    }
  }

  // the next time poll() has something to do (wall clock), or +inf
  double next() const {
    if (open_) return opened_at_ + (mode_ == Mode::kLockstep ? wait_ : offset_);
    if (mode_ == Mode::kRealtime && last_sync_) return *last_sync_ + silent_after();
    return INFINITY;
  }
  static constexpr int kSilentTicks = 3;

  std::string json() const {
    std::ostringstream o;
    o << "{\"mode\":\"" << (mode_ == Mode::kLockstep ? "lockstep" : "realtime") << "\",\"ticks\":" << ticks_
      << ",\"syncs\":" << master_.syncs() + silent_ << ",\"without_every_setpoint\":" << incomplete_
      << ",\"late_ticks_merged\":" << merged_ << ",\"silent_bus\":" << silent_ << "}";
    return o.str();
  }

 private:
  // the wait (lockstep) or the offset (realtime) is over: this tick's SYNC now
  void sync(double now) {
    bool all = true;
    for (int l : legs_) all = all && (seen_ & (1u << (l - 1)));
    if (!all) ++incomplete_;
    master_.flush();
    close(now);
  }
  double silent_after() const { return kSilentTicks * tick_; }
  void close(double now) {
    open_ = false;
    seen_ = 0;
    last_sync_ = now;
    node_.clear();
  }

  ArbiterNode node_;
  SyncMaster master_;
  Mode mode_;
  std::vector<int> legs_;
  double wait_, tick_, offset_;
  bool open_ = false;
  double opened_at_ = 0;
  std::optional<uint8_t> last_tag_;
  std::optional<double> last_sync_;
  unsigned seen_ = 0;
  uint64_t ticks_ = 0, incomplete_ = 0, silent_ = 0, merged_ = 0;
};

std::vector<int> parse_legs(const std::string& text) {
  std::vector<int> legs;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (item.size() != 1 || item[0] < '1' || item[0] > '6')
      throw BusSpecError("--sync-legs " + text + ": \"" + item + "\" is not a leg; accepted: legs 1..6, e.g. 1,2,3");
    const int l = item[0] - '0';
    if (std::find(legs.begin(), legs.end(), l) != legs.end())
      throw BusSpecError("--sync-legs " + text + ": leg " + item + " twice");
    legs.push_back(l);
  }
  if (legs.empty()) throw BusSpecError("--sync-legs: at least one leg (1..6)");
  return legs;
}

// Until SIGINT/SIGTERM or `duration` s: `step(now)` each round (it waits for input itself), the counters
// (`report`) every `report_every` s (0: never) and once at the end.
void serve_until_stopped(double report_every, double duration, const std::function<void()>& report,
                         const std::function<void(double)>& step) {
  const double t0 = wall_time();
  double next_report = t0 + report_every;
  while (true) {
    const double now = wall_time();
    if (report_every > 0 && now >= next_report) {
      report();
      next_report += report_every;
    }
    if (asv::stop_requested() || (duration > 0 && now - t0 >= duration)) break;
    step(now);
  }
  report();
}

// The SYNC node on a SocketCAN bus: it hears every frame on the interface and sends SYNC by the same rules as the
// udp bus's arbiter (TickSync); the bus itself arbitrates. Without AF_CAN, open_bus says so (exit 1).
int run_sync_node(const BusSpec& spec, TickSync::Mode mode, const std::vector<int>& legs, double wait, double tick,
                  double offset, double report_every, double duration, const std::string& legs_text) {
  try {
    std::unique_ptr<Bus> bus = open_bus(spec);
    Bus* b = bus.get();
    TickSync sync(
        spec, [b](const CanFrame& f) { return b->send(f); }, mode, legs, wait, tick, offset);
    std::fprintf(stderr, "asv_can_arbiter: SYNC node on %s (%s) for legs %s\n", spec.canonical().c_str(),
                 mode == TickSync::Mode::kLockstep ? "lockstep" : "realtime", legs_text.c_str());
    auto report = [&] {
      std::printf("{\"bus\":\"%s\",\"counters\":%s,\"sync\":%s}\n", spec.canonical().c_str(),
                  b->counters().to_json().c_str(), sync.json().c_str());
      std::fflush(stdout);
    };
    std::vector<Delivery> arrived;
    serve_until_stopped(report_every, duration, report, [&](double now) {
      b->wait(std::clamp(sync.next() - now, 0.0, 0.05));
      arrived.clear();
      b->receive(arrived);
      for (const Delivery& d : arrived) sync.on_frame(d.frame, wall_time());
      sync.poll(wall_time());
    });
  } catch (const std::exception& e) {
    std::fprintf(stderr, "asv_can_arbiter: %s\n", e.what());
    return 1;
  }
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ASV leg bus arbiter: frames from the nodes onto a udp bus in CAN arbitration order at the bitrate",
               "asv_can_arbiter"};
  std::string spec_text = "udp", bitrate_text = "1M", mirror_text, sync_text, legs_text = "1,2,3,4,5,6";
  std::size_t queue = 1024;
  double report_every = 0, duration = 0, sync_wait_ms = 100, tick_rate = 100, sync_offset = 0.5;
  app.add_option("--bus", spec_text, "udp bus spec; without ?arbiter the input is PORT + 16")->capture_default_str();
  app.add_option("--bitrate", bitrate_text, "bit rate: 500k, 1M, ... (10k .. 1M)")->capture_default_str();
  app.add_option("--queue", queue, "frames that may wait for the bus; more are dropped and counted")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 20))
      ->capture_default_str();
  app.add_option("--report-every", report_every, "print the counters (JSON) every S seconds (0: only at the end)")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--duration", duration, "stop after S seconds (0: at SIGINT/SIGTERM)")->check(CLI::Range(0.0, 1e6));
  app.add_option("--mirror", mirror_text,
                 "also send every frame put on the bus to this udp bus (GROUP:PORT at its ttl, e.g. ttl=1 to the "
                 "other namespace of ./asv up --boards 2); its nodes send to this arbiter's input")
      ->type_name("SPEC");
  app.add_option("--sync", sync_text,
                 "be the bus's SYNC producer: lockstep (SYNC once every awaited setpoint of the tick is in, or "
                 "--sync-wait-ms after the tick's first) or realtime (SYNC --sync-offset of the tick after its "
                 "first setpoint)")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--sync-legs", legs_text, "the legs whose setpoints a tick awaits (this bus's legs)")
      ->capture_default_str();
  app.add_option("--sync-wait-ms", sync_wait_ms, "lockstep: the longest wait for the awaited setpoints")
      ->check(CLI::Range(0.01, 60000.0))
      ->capture_default_str();
  app.add_option("--tick-rate", tick_rate, "realtime: the tick rate [Hz]")
      ->check(CLI::Range(0.01, 100000.0))
      ->capture_default_str();
  app.add_option("--sync-offset", sync_offset, "realtime: SYNC at this fraction of the tick after its first setpoint")
      ->check(CLI::Range(0.01, 0.99))
      ->capture_default_str();
  asv::add_version_flag(app);
  if (int rc = asv::parse_command_line(app, argc, argv); rc >= 0) return rc;
  BusSpec spec;
  Arbiter::Options opt;
  opt.queue_capacity = queue;
  std::vector<int> legs;
  try {
    spec = parse_bus_spec(spec_text);
    if (spec.kind == BusSpec::Kind::SocketCan) {
      if (sync_text.empty())
        throw BusSpecError("--bus " + spec_text +
                           ": a SocketCAN bus arbitrates by itself; on it this program is only the SYNC node: give "
                           "--sync lockstep|realtime");
      if (!mirror_text.empty()) throw BusSpecError("--mirror: only for a udp bus");
    } else if (spec.kind != BusSpec::Kind::Udp) {
      throw BusSpecError("--bus " + spec_text +
                         ": the arbiter serves udp buses (and is the SYNC node of socketcan ones)");
    }
    if (spec.kind == BusSpec::Kind::Udp && !spec.arbiter_port)
      spec = parse_bus_spec(spec.canonical() + (spec.ttl ? "&" : "?") + "arbiter");
    opt.bitrate = parse_bitrate(bitrate_text);
    if (!mirror_text.empty()) {
      opt.mirror = parse_bus_spec(mirror_text);
      if (opt.mirror->kind != BusSpec::Kind::Udp) throw BusSpecError("--mirror " + mirror_text + ": a udp bus");
      if (opt.mirror->group == spec.group && opt.mirror->port == spec.port)
        throw BusSpecError("--mirror " + mirror_text + ": the mirror needs another port than the bus's " +
                           std::to_string(spec.port));
    }
    if (!sync_text.empty()) legs = parse_legs(legs_text);
  } catch (const BusSpecError& e) {
    std::fprintf(stderr, "asv_can_arbiter: %s\n", e.what());
    return 2;
  }
  asv::install_stop_signals();
  if (spec.kind == BusSpec::Kind::SocketCan)
    return run_sync_node(spec, sync_text == "lockstep" ? TickSync::Mode::kLockstep : TickSync::Mode::kRealtime, legs,
                         sync_wait_ms * 1e-3, 1.0 / tick_rate, sync_offset / tick_rate, report_every, duration,
                         legs_text);
  try {
    Arbiter arbiter(spec, opt);
    std::optional<TickSync> sync;
    if (!sync_text.empty()) {
      sync.emplace(
          arbiter.spec(),
          [&arbiter](const CanFrame& f) {
            arbiter.release(f);
            return true;
          },
          sync_text == "lockstep" ? TickSync::Mode::kLockstep : TickSync::Mode::kRealtime, legs, sync_wait_ms * 1e-3,
          1.0 / tick_rate, sync_offset / tick_rate);
      arbiter.set_on_delivery([&](const CanFrame& f, double t) { sync->on_frame(f, t); });
      arbiter.set_timer([&] { return sync->next(); });
    }
    std::fprintf(stderr, "asv_can_arbiter: input %s:%u -> bus %s at %.0f bit/s, queue %zu%s%s\n", spec.group.c_str(),
                 *spec.arbiter_port, spec.canonical().c_str(), opt.bitrate, queue,
                 opt.mirror ? (", mirror " + opt.mirror->canonical()).c_str() : "",
                 sync ? (", SYNC " + sync_text + " for legs " + legs_text).c_str() : "");
    auto report = [&] {
      std::string s = arbiter.counters_json();
      if (sync) s = s.substr(0, s.size() - 1) + ",\"sync\":" + sync->json() + "}";
      std::printf("%s\n", s.c_str());
      std::fflush(stdout);
    };
    serve_until_stopped(report_every, duration, report, [&](double now) {
      double wait = 0.05;
      if (sync) wait = std::clamp(sync->next() - now, 0.0, wait);
      arbiter.serve_once(wait);
      if (sync) sync->poll(wall_time());
    });
  } catch (const std::exception& e) {
    std::fprintf(stderr, "asv_can_arbiter: %s\n", e.what());
    return 1;
  }
  return 0;
}
