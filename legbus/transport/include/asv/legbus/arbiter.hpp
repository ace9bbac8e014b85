// The arbiter in front of a udp bus (docs/legbus-transports.md "The arbiter"): nodes send their
// frames to the arbiter's input (the bus's group on spec.arbiter_port, by default PORT + 16); the
// arbiter puts them on the bus (GROUP:PORT) one at a time, the waiting frame with the lowest
// arbitration_key() first, each when its transmission would end (worst_case_frame_bits() / bitrate
// after it started, non-preemptive), so that a udp bus has the timing of a real one. The frames keep
// the timestamp their sender gave them (their release), so receivers measure release -> delivery.
// Optionally it mirrors every frame it puts on the bus to a second port at another ttl (the other board
// of ./asv up --boards 2, docs/legbus.md "In the process set"), and it releases frames of its own node
// (the SYNC producer of asv_can_arbiter --sync).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "asv/legbus/bus.hpp"
#include "asv/legbus/udp_bus.hpp"

namespace asv::legbus {

class Arbiter {
 public:
  struct Options {
    double bitrate = 1e6;
    std::size_t queue_capacity = 1024;  // frames waiting; an arrival beyond it is dropped (counted)
    int receive_buffer = 4 * 1024 * 1024;
    // also send every frame put on the bus to mirror->group:mirror->port with mirror->ttl (no multicast loop:
    // the copies are for the other namespace only); its receivers send back to this arbiter's input
    std::optional<BusSpec> mirror;
  };
  // `spec`: a udp spec with arbiter_port set (the input). Throws std::runtime_error (network
  // refused, sockets) or BusSpecError.
  Arbiter(const BusSpec& spec, const Options& options);
  ~Arbiter();
  Arbiter(const Arbiter&) = delete;
  Arbiter& operator=(const Arbiter&) = delete;

  // Serves until `stop()` returns true (checked at least every 50 ms).
  template <class Stop>
  void run(Stop&& stop) {
    while (!stop()) serve_once(0.05);
  }
  // One round: takes the input, emits the frame whose transmission has ended, waits at most
  // `max_wait` s (less when a transmission ends sooner).
  void serve_once(double max_wait);

  // Called with every frame put on the bus (a node on the bus sees it now) and the end of its transmission [s].
  void set_on_delivery(std::function<void(const CanFrame&, double)> f) { on_delivery_ = std::move(f); }
  // A timer of the arbiter's own node: serve_once() sleeps no later than the wall time [s] it returns (+inf: none).
  void set_timer(std::function<double()> f) { timer_ = std::move(f); }
  // A frame of the arbiter's own node (SYNC), released now: it queues for the bus like any arrival.
  void release(const CanFrame& f);

  struct Counters {
    uint64_t arrived = 0;       // valid frames taken from the input
    uint64_t forwarded = 0;     // frames put on the bus
    uint64_t dropped_full = 0;  // arrivals refused on a full queue
    uint64_t send_failed = 0;   // datagrams the socket refused
    uint64_t released = 0;      // frames of the arbiter's own node (release())
    uint64_t mirrored = 0;      // frames sent to the mirror
    uint64_t mirror_failed = 0;
    uint64_t kernel_drops = 0;  // input datagrams the kernel dropped (SO_RXQ_OVFL)
    std::array<uint64_t, kWireRejectKinds> rejected{};
    std::size_t max_queue = 0;  // the most frames that waited at once
    double busy_time = 0;       // [s] of transmissions
    double max_late = 0;        // [s] the most an emission came after its nominal end (scheduling)
    double sum_late = 0;
  };
  const Counters& counters() const { return counters_; }
  std::string counters_json() const;
  double frame_time(const CanFrame& f) const;
  const BusSpec& spec() const { return spec_; }

 private:
  struct Waiting {
    WireFrame frame;
    double arrival;  // kernel receive time [s]
  };
  void take_input();
  void emit_due();
  void start_next();

  BusSpec spec_;
  Options options_;
  UdpSockets sockets_;
  std::multimap<std::pair<uint64_t, uint64_t>, Waiting> queue_;
  uint64_t seq_ = 0;
  bool transmitting_ = false;
  Waiting current_{};
  double busy_until_ = 0, current_end_ = 0;
  std::vector<uint8_t> out_;
  Counters counters_;
  std::function<void(const CanFrame&, double)> on_delivery_;
  std::function<double()> timer_;
  int mirror_fd_ = -1;
};

}  // namespace asv::legbus
