#include "asv/render/scene_state.hpp"

#include <cmath>

#include "asv/messages.hpp"

namespace asv::render {

int64_t frame_count(double duration_s, double fps) {
  if (!(duration_s > 0.0) || !(fps > 0.0)) return 0;
  return std::llround(duration_s * fps);
}

int64_t frame_tick(int64_t frame, double fps, double dt) {
  return static_cast<int64_t>(std::floor(double(frame) / (fps * dt) + 0.5));
}

int64_t last_frame_at_or_before(int64_t tick, double fps, double dt) {
  // frame_tick is monotone: start from the estimate and correct
  int64_t i = static_cast<int64_t>(std::floor((double(tick) + 0.5) * fps * dt));
  if (i < 0) i = 0;
  while (i > 0 && frame_tick(i, fps, dt) > tick) --i;
  while (frame_tick(i + 1, fps, dt) <= tick) ++i;
  return i;
}

TickAssembler::TickAssembler(Callback on_tick, bool newest_legs, std::size_t max_events)
    : cb_(std::move(on_tick)), newest_legs_(newest_legs), max_events_(max_events) {}

void TickAssembler::body(const body_state_t& b) {
  if (last_tick_ > 0 && b.tick <= last_tick_) return;
  // realtime, or a lockstep tick that went on without some leg (faulty, or its state missed):
  // the legs whose state for this tick is not in keep their last one
  if (newest_legs_ || tick_without_some_leg(b)) {
    auto it = pending_.find(b.tick);
    if (it != pending_.end()) {
      for (int i = 0; i < 6; ++i)
        if (it->second.have & (1 << i)) {
          state_.legs[i] = it->second.legs[i];
          state_.have_leg[i] = true;
        }
    }
    pending_.erase(pending_.begin(), pending_.upper_bound(b.tick));
    state_.body = b;
    state_.have_body = true;
    last_tick_ = b.tick;
    cb_(state_);
    return;
  }
  pending_[b.tick].body = b;
  try_complete(b.tick);
}

void TickAssembler::leg(const leg_state_t& l) {
  if (l.leg < 1 || l.leg > 6) return;
  if (l.tick < last_tick_) return;
  if (newest_legs_) {
    // realtime: the newest state of each leg is what is drawn
    if (!state_.have_leg[l.leg - 1] || l.tick >= state_.legs[l.leg - 1].tick) {
      state_.legs[l.leg - 1] = l;
      state_.have_leg[l.leg - 1] = true;
    }
    return;
  }
  Pending& p = pending_[l.tick];
  p.legs[l.leg - 1] = l;
  p.have |= 1 << (l.leg - 1);
  try_complete(l.tick);
}

void TickAssembler::try_complete(int64_t tick) {
  auto it = pending_.find(tick);
  if (it == pending_.end() || !it->second.body || it->second.have != 0x3f) return;
  state_.body = *it->second.body;
  for (int i = 0; i < 6; ++i) {
    state_.legs[i] = it->second.legs[i];
    state_.have_leg[i] = true;
  }
  state_.have_body = true;
  pending_.erase(pending_.begin(), std::next(it));
  last_tick_ = tick;
  cb_(state_);
}

void TickAssembler::event(const event_t& e) {
  if (e.severity < event_t::SEV_WARNING) return;
  state_.events.push_back(e);
  while (state_.events.size() > max_events_) state_.events.pop_front();
}

void TickAssembler::driver(const driver_command_t& d) { state_.driver = d; }

}  // namespace asv::render
