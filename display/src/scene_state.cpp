#include "asv/render/scene_state.hpp"

#include <cmath>

#include "asv/leg_kinematics.hpp"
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

SceneState true_pose_scene(const SceneState& s) {
  if (!s.plant) return s;
  SceneState t = s;
  const plant_state_t& p = *s.plant;
  for (int j = 0; j < 3; ++j) t.body.position[j] = p.position[j], t.body.euler[j] = p.euler[j];
  for (int i = 0; i < 6; ++i) {
    leg_state_t& l = t.legs[i];
    const int leg = i + 1;
    const JointValues q{p.joints[i][0], p.joints[i][1], p.joints[i][2]};
    l.d1 = q.d1, l.d2 = q.d2, l.theta = q.theta;
    const Vec3 foot = forward_kinematics(leg, q);
    for (int j = 0; j < 3; ++j) l.foot_body[j] = foot[j], l.foot_earth[j] = p.foot_earth[i][j];
    const std::optional<Linkage> k = linkage(leg, q);
    l.linkage_closed = k.has_value();
    if (k) {
      l.alpha = k->alpha, l.gamma = k->gamma;
      for (int j = 0; j < 3; ++j) l.knee[j] = k->knee[j];
    } else {
      l.alpha = l.gamma = std::nan("");
      for (double& x : l.knee) x = std::nan("");
    }
    l.sub_phase = p.contact[i] ? leg_state_t::SUB_SUPPORT : leg_state_t::SUB_TRANSFER;
    t.have_leg[i] = true;
  }
  return t;
}

void SceneAssembler::driver(const driver_command_t& d) { state_.driver = d; }

}  // namespace asv::render
