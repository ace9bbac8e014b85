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

SceneAssembler::SceneAssembler(Callback on_tick, bool newest_legs, std::size_t max_events)
    : cb_(std::move(on_tick)),
      newest_legs_(newest_legs),
      max_events_(max_events),
      ticks_({newest_legs ? TickRelease::kAtHead : TickRelease::kComplete, tick_without_some_leg},
             [this](const Ticks::Tick& t) { this->on_tick(t); }) {}

void SceneAssembler::body(const body_state_t& b) { ticks_.head(b.tick, b); }

void SceneAssembler::leg(const leg_state_t& l, bool valid) {
  if (l.leg < 1 || l.leg > 6) return;
  ticks_.part(static_cast<std::size_t>(l.leg - 1), l.tick, l, valid);
}

void SceneAssembler::on_tick(const Ticks::Tick& t) {
  for (std::size_t i = 0; i < 6; ++i) {
    // lockstep: a leg missing from this tick keeps the state drawn last; realtime: its newest state
    const leg_state_t* l = t.part[i] ? t.part[i] : (newest_legs_ ? t.newest[i] : nullptr);
    if (!l) continue;
    state_.legs[i] = *l;
    state_.have_leg[i] = true;
  }
  state_.body = *t.head;
  state_.have_body = true;
  cb_(state_);
}

void SceneAssembler::event(const event_t& e) {
  if (e.severity < event_t::SEV_WARNING) return;
  state_.events.push_back(e);
  while (state_.events.size() > max_events_) state_.events.pop_front();
}

void SceneAssembler::driver(const driver_command_t& d) { state_.driver = d; }

}  // namespace asv::render
