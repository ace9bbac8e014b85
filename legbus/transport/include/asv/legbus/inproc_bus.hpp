// The inproc leg bus (docs/legbus-transports.md "inproc"): deterministic, in simulated time, on the
// engine's in-process dispatcher (asv::InprocTransport). Frames queued by the nodes contend by
// identifier priority (CAN arbitration: the lower identifier wins; non-preemptive: a frame being
// transmitted finishes; a frame released up to one bit time after the bus went idle still joins the
// arbitration then), and each is delivered when its transmission ends, worst_case_frame_bits() /
// bitrate after it started. The bus's clock moves only when the engine moves it (advance_to(),
// run_until_idle()); every delivery records its latency, release to end of transmission.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "asv/legbus/bus.hpp"

namespace asv {
class InprocTransport;
}

namespace asv::legbus {

class InprocBus;

// One node's connection to an InprocBus (a Bus): send() releases a frame at the bus's current
// time; receive() takes what was delivered to this node (never its own frames, as on SocketCAN).
class InprocEndpoint final : public Bus {
 public:
  ~InprocEndpoint() override;
  bool send(const CanFrame& frame) override;
  std::size_t receive(std::vector<Delivery>& out, std::size_t max = SIZE_MAX) override;
  bool wait(double /*timeout*/) override { return !inbox_.empty(); }
  // Called after each delivery to this endpoint (from the dispatcher's task when the bus has one).
  void set_on_arrival(std::function<void()> f) { on_arrival_ = std::move(f); }
  const std::string& name() const { return name_; }
  int index() const { return index_; }

 private:
  friend class InprocBus;
  InprocEndpoint(InprocBus* bus, int index, std::string name);
  void deliver(const Delivery& d);
  InprocBus* bus_;
  int index_;
  std::string name_;
  std::deque<Delivery> inbox_;
  std::function<void()> on_arrival_;
};

// InprocBus's options.
struct InprocBusOptions {
  double bitrate = 1e6;                // bit/s
  std::size_t queue_capacity = 4096;   // frames waiting for the bus; send() beyond it is refused (queue_full)
  std::size_t inbox_capacity = 65536;  // deliveries waiting in one endpoint; beyond: dropped, counted as kernel_drops
  bool keep_records = false;           // keep every delivery's Record (tests, short runs)
};

class InprocBus {
 public:
  using Options = InprocBusOptions;
  // `dispatcher`: deliveries are posted onto its FIFO (InprocTransport::post), in order with the
  // engine's messages; nullptr: delivered into the endpoints' inboxes at once.
  explicit InprocBus(Options options = {}, asv::InprocTransport* dispatcher = nullptr);
  ~InprocBus();
  InprocBus(const InprocBus&) = delete;
  InprocBus& operator=(const InprocBus&) = delete;

  std::unique_ptr<InprocEndpoint> attach(std::string name);

  double now() const { return 1e-9 * static_cast<double>(now_ns_); }
  double bitrate() const { return options_.bitrate; }
  double bit_time() const { return 1.0 / options_.bitrate; }
  // The frame's worst-case time on the bus: worst_case_frame_bits(data bytes, extended) / bitrate (a
  // remote frame carries no data bytes).
  double frame_time(const CanFrame& f) const { return 1e-9 * static_cast<double>(frame_ns(f)); }

  bool idle() const { return pending_.empty(); }
  // When the next transmission ends (+inf when nothing waits).
  double next_delivery() const;
  // Completes the next transmission: the clock moves to its end and the frame is delivered to every
  // other endpoint. False when nothing waits. Does not run the dispatcher.
  bool step();
  // Completes every transmission that ends at or before `t` [s] (with a dispatcher: running its FIFO
  // to empty after each delivery, so that what the handlers send is released at that delivery's
  // time), then sets the clock to `t` (never backwards).
  void advance_to(double t);
  // Steps (and dispatches) until nothing waits, at most until `limit` [s]; returns now().
  double run_until_idle(double limit = std::numeric_limits<double>::infinity());

  struct Record {
    uint32_t id;
    bool extended;
    int sender;                  // endpoint index
    double release, start, end;  // [s]; latency = end - release
    double latency() const { return end - release; }
  };
  const std::vector<Record>& records() const { return records_; }
  struct FrameStats {
    uint64_t frames = 0;
    double min_latency = std::numeric_limits<double>::infinity(), max_latency = 0, sum_latency = 0;
  };
  // By (extended, id), every delivery since the start.
  const std::map<std::pair<bool, uint32_t>, FrameStats>& stats() const { return stats_; }
  uint64_t delivered() const { return delivered_; }
  double busy_time() const { return 1e-9 * static_cast<double>(busy_ns_); }  // [s] transmitting since the start

 private:
  friend class InprocEndpoint;
  struct Pending {
    CanFrame frame;
    int sender;
    int64_t release_ns;
  };
  int64_t frame_ns(const CanFrame& f) const;
  bool enqueue(int sender, const CanFrame& f, Refuse& why);
  void detach(int index);
  // The next transmission: the waiting frame that wins arbitration, and its start.
  std::multimap<std::pair<uint64_t, uint64_t>, Pending>::iterator next(int64_t& start_ns);
  void dispatch();
  void deliver_all(int sender, const Delivery& d);  // to every endpoint but the sender, in index order

  Options options_;
  asv::InprocTransport* dispatcher_;
  int64_t now_ns_ = 0, busy_until_ns_ = 0, busy_ns_ = 0;
  uint64_t seq_ = 0, delivered_ = 0;
  std::multimap<std::pair<uint64_t, uint64_t>, Pending> pending_;  // (arbitration_key, release order)
  std::vector<InprocEndpoint*> endpoints_;                         // by index; nullptr: detached
  std::vector<Record> records_;
  std::map<std::pair<bool, uint32_t>, FrameStats> stats_;
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);  // for tasks still in the dispatcher's FIFO
};

}  // namespace asv::legbus
