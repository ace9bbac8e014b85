#include "asv/recorder_node.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "asv/event_t.hpp"
#include "asv/messages.hpp"
#include "asv/tick_ack_t.hpp"

namespace asv {

RecorderNode::RecorderNode(TransportRef transport, RecorderOptions options, Clock clock)
    : lcm_(std::move(transport)), opt_(std::move(options)), clock_(std::move(clock)), subs_(lcm_, counters_) {
  if (!opt_.trace_path.empty()) trace_ = std::make_unique<TraceWriter>(opt_.trace_path);
  if (!opt_.log_path.empty()) {
    log_ = std::make_unique<lcm::LogFile>(opt_.log_path, "w");
    if (!log_->good())
      throw std::runtime_error(opt_.log_path + ": cannot write the event log: " + std::strerror(errno));
    // subscribed first, so the log sees every message before any handler reacts to it
    subs_.on_raw(".*", [this](const lcm::ReceiveBuffer* rb, const std::string& ch) {
      lcm::LogEvent ev;
      ev.eventnum = logged_;
      ev.timestamp = clock_();  // wall clock: playback reproduces the recorded pace
      ev.channel = ch;
      ev.datalen = static_cast<int32_t>(rb->data_size);
      ev.data = rb->data;
      if (log_->writeEvent(&ev) == 0) ++logged_;
    });
  }
  subs_.on<body_state_t>("BODY_STATE", [this](const body_state_t& b, const std::string&) { on_body(b); });
  subs_.on<leg_state_t>("LEG_STATE_[1-6]", [this](const leg_state_t& l, const std::string&) { on_leg(l); });
  subs_.on<event_t>("EVENT", [this](const event_t& e, const std::string&) {
    if (e.kind == event_t::KIND_RUN_FINISHED) run_finished_ = true;
  });
}

RecorderNode::~RecorderNode() {
  try {
    close();
  } catch (...) {
  }
}

void RecorderNode::close() {
  if (log_) log_.reset();
  if (trace_) {
    std::unique_ptr<TraceWriter> t = std::move(trace_);
    t->close();
  }
}

void RecorderNode::on_body(const body_state_t& b) {
  if (b.tick <= last_written_) return;
  // realtime, or a lockstep tick that went on without some leg (faulty, or its state missed):
  // the row takes the newest state of a leg whose state for this tick is not in
  if (!opt_.lockstep || tick_without_some_leg(b)) {
    std::array<leg_state_t, 6> legs{};
    bool late = false;
    const auto it = pending_.find(b.tick);
    for (int i = 0; i < 6; ++i) {
      if (it != pending_.end() && (it->second.have_legs & (1 << i))) {
        legs[i] = it->second.legs[i];
      } else if (newest_[i]) {
        legs[i] = *newest_[i];
        late = true;
      } else {
        return;  // no state of this leg yet at all: no row
      }
    }
    late_rows_ += late;
    pending_.erase(pending_.begin(), pending_.upper_bound(b.tick));
    write_row(b, legs);
    return;
  }
  pending_[b.tick].body = b;
  try_write(b.tick);
}

void RecorderNode::on_leg(const leg_state_t& l) {
  if (l.leg < 1 || l.leg > 6) return;
  if (!newest_[l.leg - 1] || l.tick > newest_[l.leg - 1]->tick) newest_[l.leg - 1] = l;
  if (l.tick <= last_written_) return;
  Pending& p = pending_[l.tick];
  p.legs[l.leg - 1] = l;
  p.have_legs |= 1 << (l.leg - 1);
  try_write(l.tick);
}

void RecorderNode::try_write(int64_t tick) {
  auto it = pending_.find(tick);
  if (it == pending_.end() || !it->second.body || it->second.have_legs != 0x3f) return;
  const body_state_t body = *it->second.body;
  const std::array<leg_state_t, 6> legs = it->second.legs;
  // older incomplete ticks can no longer complete in order
  pending_.erase(pending_.begin(), std::next(it));
  write_row(body, legs);
}

void RecorderNode::write_row(const body_state_t& b, const std::array<leg_state_t, 6>& legs) {
  if (trace_) trace_->write(b, legs);
  summary_.add(b);
  ++rows_;
  last_written_ = b.tick;
  if (opt_.acknowledge) {
    tick_ack_t a{};
    a.utime = clock_();
    a.tick = b.tick;
    set_text(a.node, opt_.name);
    publish(lcm_, "TICK_ACK", a);
  }
}

}  // namespace asv
