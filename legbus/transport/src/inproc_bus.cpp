// The inproc leg bus (inproc_bus.hpp).
#include "asv/legbus/inproc_bus.hpp"

#include <cmath>
#include <stdexcept>

#include "asv/transport.hpp"

namespace asv::legbus {

// ------------------------------------------------------------------------------------ endpoint

InprocEndpoint::InprocEndpoint(InprocBus* bus, int index, std::string name)
    : Bus(BusSpec{}), bus_(bus), index_(index), name_(std::move(name)) {}

InprocEndpoint::~InprocEndpoint() {
  if (bus_) bus_->detach(index_);
}

bool InprocEndpoint::send(const CanFrame& frame) {
  Refuse why{};
  if (!bus_) why = Refuse::Io;
  if (!bus_ || !bus_->enqueue(index_, frame, why)) {
    ++counters_.refused[static_cast<std::size_t>(why)];
    return false;
  }
  ++counters_.sent;
  return true;
}

std::size_t InprocEndpoint::receive(std::vector<Delivery>& out, std::size_t max) {
  std::size_t n = 0;
  while (n < max && !inbox_.empty()) {
    out.push_back(inbox_.front());
    inbox_.pop_front();
    ++n;
  }
  return n;
}

void InprocEndpoint::deliver(const Delivery& d) {
  if (bus_ && inbox_.size() >= bus_->options_.inbox_capacity) {
    ++counters_.kernel_drops;
    return;
  }
  ++counters_.received;
  inbox_.push_back(d);
  if (on_arrival_) on_arrival_();
}

// ------------------------------------------------------------------------------------ bus

InprocBus::InprocBus(Options options, asv::InprocTransport* dispatcher) : options_(options), dispatcher_(dispatcher) {
  if (!(options_.bitrate >= 1e3 && options_.bitrate <= 1e7))
    throw std::invalid_argument("InprocBus: bitrate " + std::to_string(options_.bitrate) + " bit/s outside 1k .. 10M");
  if (options_.queue_capacity == 0) throw std::invalid_argument("InprocBus: queue_capacity 0");
}

InprocBus::~InprocBus() {
  for (InprocEndpoint* e : endpoints_)
    if (e) e->bus_ = nullptr;
}

std::unique_ptr<InprocEndpoint> InprocBus::attach(std::string name) {
  std::unique_ptr<InprocEndpoint> e(new InprocEndpoint(this, static_cast<int>(endpoints_.size()), std::move(name)));
  endpoints_.push_back(e.get());
  return e;
}

void InprocBus::detach(int index) { endpoints_[static_cast<std::size_t>(index)] = nullptr; }

int64_t InprocBus::frame_ns(const CanFrame& f) const {
  const int bits = worst_case_frame_bits(f.remote ? 0 : f.dlc, f.extended);
  return std::llround(static_cast<double>(bits) * 1e9 / options_.bitrate);
}

bool InprocBus::enqueue(int sender, const CanFrame& f, Refuse& why) {
  if (!valid_frame(f)) return why = Refuse::Invalid, false;
  if (pending_.size() >= options_.queue_capacity) return why = Refuse::QueueFull, false;
  pending_.emplace(std::make_pair(arbitration_key(f), seq_++), Pending{f, sender, now_ns_});
  return true;
}

std::multimap<std::pair<uint64_t, uint64_t>, InprocBus::Pending>::iterator InprocBus::next(int64_t& start_ns) {
  int64_t first_release = INT64_MAX;
  for (const auto& [k, p] : pending_) first_release = std::min(first_release, p.release_ns);
  // the bus is free at busy_until, or (idle) at the first release; a frame released up to one bit
  // time after that (during the start-of-frame bit) still takes part in the arbitration, as the
  // response-time analysis assumes (Davis et al. 2007, the tau_bit in eq. 4)
  start_ns = std::max(busy_until_ns_, first_release);
  const int64_t joins_until = start_ns + std::llround(1e9 / options_.bitrate);
  for (auto it = pending_.begin(); it != pending_.end(); ++it)
    if (it->second.release_ns <= joins_until) return it;
  return pending_.end();  // not reached: the first release is <= start
}

double InprocBus::next_delivery() const {
  if (pending_.empty()) return std::numeric_limits<double>::infinity();
  int64_t start = 0;
  const auto it = const_cast<InprocBus*>(this)->next(start);
  return 1e-9 * static_cast<double>(start + frame_ns(it->second.frame));
}

bool InprocBus::step() {
  if (pending_.empty()) return false;
  int64_t start = 0;
  const auto it = next(start);
  const Pending p = it->second;
  pending_.erase(it);
  const int64_t dur = frame_ns(p.frame), end = start + dur;
  busy_until_ns_ = end;
  busy_ns_ += dur;
  now_ns_ = std::max(now_ns_, end);
  ++delivered_;
  const Record r{p.frame.id,
                 p.frame.extended,
                 p.sender,
                 1e-9 * static_cast<double>(p.release_ns),
                 1e-9 * static_cast<double>(start),
                 1e-9 * static_cast<double>(end)};
  if (options_.keep_records) records_.push_back(r);
  FrameStats& s = stats_[{p.frame.extended, p.frame.id}];
  ++s.frames;
  s.min_latency = std::min(s.min_latency, r.latency());
  s.max_latency = std::max(s.max_latency, r.latency());
  s.sum_latency += r.latency();
  const Delivery d{p.frame, r.end, r.release};
  if (dispatcher_) {
    // One task per frame delivers it to every endpoint in index order: the same order of deliveries (and of
    // whatever their arrival handlers post) as one task per endpoint, posted back to back, would give.
    // By index: an endpoint may be gone when the task runs; the task may run after the bus is gone: `alive`
    // says whether it still exists.
    dispatcher_->post([this, alive = std::weak_ptr<bool>(alive_), sender = p.sender, d] {
      if (alive.expired()) return;
      deliver_all(sender, d);
    });
  } else {
    deliver_all(p.sender, d);
  }
  return true;
}

void InprocBus::deliver_all(int sender, const Delivery& d) {
  // endpoints_ may grow while a handler runs (a restarted controller attaches): index, not iterators
  for (std::size_t i = 0; i < endpoints_.size(); ++i)
    if (static_cast<int>(i) != sender && endpoints_[i]) endpoints_[i]->deliver(d);
}

void InprocBus::dispatch() {
  if (dispatcher_) dispatcher_->dispatch_all();
}

void InprocBus::advance_to(double t) {
  const int64_t t_ns = std::llround(t * 1e9);
  while (!pending_.empty()) {
    int64_t start = 0;
    const auto it = next(start);
    if (start + frame_ns(it->second.frame) > t_ns) break;
    step();
    dispatch();
  }
  now_ns_ = std::max(now_ns_, t_ns);
}

double InprocBus::run_until_idle(double limit) {
  const int64_t limit_ns = std::isfinite(limit) ? std::llround(limit * 1e9) : INT64_MAX;
  dispatch();
  while (!pending_.empty()) {
    int64_t start = 0;
    const auto it = next(start);
    if (start + frame_ns(it->second.frame) > limit_ns) break;
    step();
    dispatch();
  }
  return now();
}

}  // namespace asv::legbus
