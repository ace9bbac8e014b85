#include "asv/recorder_node.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "asv/event_t.hpp"
#include "asv/messages.hpp"
#include "asv/tick_ack_t.hpp"

namespace asv {

RecorderNode::RecorderNode(TransportRef transport, RecorderOptions options, Clock clock)
    : lcm_(std::move(transport)),
      opt_(std::move(options)),
      clock_(std::move(clock)),
      subs_(lcm_, counters_),
      ticks_({opt_.lockstep ? TickRelease::kComplete : TickRelease::kAtHead, tick_without_some_leg, true},
             [this](const Ticks::Tick& t) { on_tick(t); }) {
  if (!opt_.trace_path.empty())
    trace_ = std::make_unique<TraceWriter>(opt_.trace_path, opt_.leg_bus, opt_.law_group, opt_.plant, opt_.dynamics);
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
      if (log_error_) return;  // the log stopped at a failed write (recording_health.cpp)
      if (log_->writeEvent(&ev) == 0)
        ++logged_;
      else
        fail_log(errno);
    });
  }
  // hostile input is refused by content before the assembler (guard_: input_checks.hpp)
  subs_.on<body_state_t>("BODY_STATE", [this](const body_state_t& b, const std::string&) {
    if (!guard_.body(b, clock_())) return;
    // held for a restarted supervisor (held_state.cpp) only when the assembler takes it: a tick far
    // ahead or an old one (a replay) is no state to rebuild from
    if (ticks_.head(b.tick, b) != TickAdmit::kRefused) held_body_ = b;
  });
  subs_.on<leg_state_t>("LEG_STATE_[1-6]", [this](const leg_state_t& l, const std::string& ch) {
    bool valid = true;
    const int slot = guard_.leg(l, ch, clock_(), &valid);
    if (slot >= 0) ticks_.part(static_cast<std::size_t>(slot), l.tick, l, valid);
  });
  if (opt_.leg_bus)
    subs_.on<leg_actuators_t>("LEG_ACTUATORS_[1-6]", [this](const leg_actuators_t& a, const std::string&) {
      if (a.leg < 1 || a.leg > 6 || a.tick < 0) return;
      const std::size_t i = static_cast<std::size_t>(a.leg - 1);
      actuators_[i][static_cast<std::size_t>(a.tick) % kActuatorSlots] = a;
      newest_actuators_[i] = std::max(newest_actuators_[i], a.tick);
    });
  if (opt_.plant)
    subs_.on<plant_state_t>("PLANT_STATE", [this](const plant_state_t& p, const std::string&) { on_plant(p); });
  if (opt_.law_group)
    subs_.on<law_state_t>("LAW_STATE", [this](const law_state_t& l, const std::string&) {
      if (l.tick >= 0) law_[static_cast<std::size_t>(l.tick) % kLawSlots] = l;
    });
  if (opt_.dynamics)  // the dyn group (docs/trace_format.md "The dyn group")
    subs_.on<dynamics_t>("DYNAMICS", [this](const dynamics_t& d, const std::string&) {
      if (d.tick >= 0) dyn_[static_cast<std::size_t>(d.tick) % kLawSlots] = d;
    });
  subs_.on<event_t>("EVENT", [this](const event_t& e, const std::string&) {
    if (e.kind == event_t::KIND_RUN_FINISHED && guard_.event_from(e, "supervisor", clock_())) run_finished_ = true;
  });
  hold_supervisor_output();
}

RecorderNode::~RecorderNode() {
  try {
    close();
  } catch (...) {
  }
}

void RecorderNode::close() {
  if (held_) {  // the last row never got its PLANT_STATE
    const HeldRow h = *held_;
    held_.reset();
    emit_row(h.body, h.legs);
  }
  if (log_) log_.reset();
  if (trace_) {
    std::unique_ptr<TraceWriter> t = std::move(trace_);
    t->close();
    if (t->error() && !trace_reported_) {  // the disk filled with the last rows (recording_health.cpp)
      trace_reported_ = true;
      report_failure(opt_.trace_path, "trace", t->error(), t->bytes_kept());
    }
  }
}

can_frame_t make_can_frame_record(const std::string& bus, int64_t utime_us, uint32_t id, bool extended, bool remote,
                                  uint8_t dlc, const uint8_t* data) {
  can_frame_t f{};
  f.utime = utime_us;
  set_text(f.bus, bus);
  f.id = static_cast<int32_t>(id);
  f.extended = extended;
  f.remote = remote;
  f.dlc = static_cast<int8_t>(dlc > 8 ? 8 : dlc);
  if (!remote)
    for (int i = 0; i < f.dlc; ++i) f.data[i] = data[i];
  return f;
}

bool RecorderNode::log_frame(const can_frame_t& f) {
  if (!log_) return false;
  const int n = f.getEncodedSize();
  frame_buf_.resize(static_cast<std::size_t>(n));
  if (f.encode(frame_buf_.data(), 0, n) != n) return false;
  lcm::LogEvent ev;
  ev.eventnum = logged_;
  ev.timestamp = f.utime;  // the frame's delivery on the bus (simulated time in asv_sim)
  ev.channel = "CAN_FRAME";
  ev.datalen = n;
  ev.data = frame_buf_.data();
  if (log_->writeEvent(&ev) != 0) return false;
  ++logged_;
  ++frames_logged_;
  return true;
}

void RecorderNode::on_tick(const Ticks::Tick& t) {
  // a leg whose state for this tick is not in (realtime: late; lockstep: faulty or missed) is
  // written with its newest state; the assembler releases no tick before every leg has one
  std::array<leg_state_t, 6> legs;
  bool late = false;
  for (std::size_t i = 0; i < 6; ++i) {
    late = late || !t.part[i];
    legs[i] = t.part[i] ? *t.part[i] : *t.newest[i];
  }
  late_rows_ += late;
  write_row(*t.head, legs);
}

std::array<leg_actuators_t, 6> RecorderNode::actuators_of(int64_t tick) const {
  std::array<leg_actuators_t, 6> out{};
  for (std::size_t i = 0; i < 6; ++i) {
    if (newest_actuators_[i] < 0) continue;
    const leg_actuators_t& at = actuators_[i][static_cast<std::size_t>(tick) % kActuatorSlots];
    out[i] = at.tick == tick ? at : actuators_[i][static_cast<std::size_t>(newest_actuators_[i]) % kActuatorSlots];
  }
  return out;
}

// The plant group: row k waits for PLANT_STATE k (the vehicle answers BODY_STATE k with it).
void RecorderNode::on_plant(const plant_state_t& p) {
  if (p.tick < plant_state_.tick && p.tick != 1) return;  // an old one (tick 1: a fresh supervisor's run)
  plant_state_ = p;
  if (held_ && held_->body.tick <= p.tick) {
    const HeldRow h = *held_;
    held_.reset();
    emit_row(h.body, h.legs);
  }
}

void RecorderNode::write_row(const body_state_t& b, const std::array<leg_state_t, 6>& legs) {
  if (!opt_.plant || plant_state_.tick == b.tick) return emit_row(b, legs);
  if (held_) {  // its PLANT_STATE did not come before the next row: with the newest
    const HeldRow h = *held_;
    held_.reset();
    emit_row(h.body, h.legs);
  }
  held_ = HeldRow{b, legs};
}

void RecorderNode::emit_row(const body_state_t& b, const std::array<leg_state_t, 6>& legs) {
  const law_state_t* law = nullptr;
  if (opt_.law_group) {
    const law_state_t& l = law_[static_cast<std::size_t>(b.tick) % kLawSlots];
    if (l.tick == b.tick) law = &l, summary_.add_law(l);
  }
  const dynamics_t* dyn = nullptr;
  if (opt_.dynamics) {
    const dynamics_t& d = dyn_[static_cast<std::size_t>(b.tick) % kLawSlots];
    if (d.tick == b.tick) dyn = &d, summary_.dyn.add(d);
  }
  if (trace_) {
    if (opt_.leg_bus || opt_.law_group || opt_.plant || opt_.dynamics) {
      const std::array<leg_actuators_t, 6> act = opt_.leg_bus ? actuators_of(b.tick) : std::array<leg_actuators_t, 6>{};
      trace_->write(b, legs, opt_.leg_bus ? &act : nullptr, law, opt_.plant ? &plant_state_ : nullptr, dyn);
    } else {
      trace_->write(b, legs);
    }
  }
  summary_.add(b);
  ++rows_;
  if (opt_.acknowledge) {
    publish(lcm_, "TICK_ACK", make_tick_ack(b.tick, opt_.name, clock_()));
  }
}

}  // namespace asv
