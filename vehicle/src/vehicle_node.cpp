#include "asv/vehicle_node.hpp"

#include <cmath>
#include <iterator>

#include "asv/tick_ack_t.hpp"

namespace asv {

namespace {
bool finite_all(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}
}  // namespace

VehicleNode::VehicleNode(TransportRef transport, VehicleNodeOptions options, Clock clock)
    : lcm_(std::move(transport)),
      opt_(std::move(options)),
      clock_(std::move(clock)),
      subs_(lcm_, counters_),
      model_(opt_.model) {
  subs_.on<leg_command_t>("LEG_COMMAND", [this](const leg_command_t& m, const std::string&) { on_command(m); });
  for (int leg = 1; leg <= kNumLegs; ++leg)
    subs_.on<leg_state_t>(leg_state_channel(leg),
                          [this, leg](const leg_state_t& m, const std::string&) { on_leg(m, leg); });
  subs_.on<body_state_t>("BODY_STATE", [this](const body_state_t& b, const std::string&) { on_body(b); });
}

VehicleNode::Pending* VehicleNode::pending_for(int64_t tick) {
  // before the first BODY_STATE any tick is possible (the vehicle may join a running set)
  if (tick < 1 || (last_tick_ > 0 && tick > last_tick_ + kMaxAhead)) {
    ++counters_.rejected;
    return nullptr;
  }
  if (tick <= last_tick_) {
    // that tick is done (a late state: its leg was silent then); tick 1 may be a fresh run's
    if (tick == 1) return &restart_;
    ++late_;
    return nullptr;
  }
  auto it = pending_.find(tick);
  if (it != pending_.end()) return &it->second;
  if (pending_.size() >= kMaxPending) {
    // full: keep the nearest ticks (the farthest is the least likely to be real)
    auto last = std::prev(pending_.end());
    if (last->first < tick) {
      ++counters_.rejected;
      return nullptr;
    }
    pending_.erase(last);
    ++counters_.rejected;
  }
  return &pending_[tick];
}

void VehicleNode::on_command(const leg_command_t& m) {
  if (!m.reset) return;  // only the reset flag matters to the vehicle
  if (Pending* p = pending_for(m.tick)) p->reset = true;
}

void VehicleNode::on_leg(const leg_state_t& m, int channel_leg) {
  const double q[3] = {m.d1, m.d2, m.theta};
  if (m.leg != channel_leg || !finite_all(q, 3)) {
    ++counters_.rejected;  // not a setpoint: the actuators of that leg hold
    return;
  }
  if (m.tick <= last_tick_ && m.tick != 1 && m.tick >= 1) {
    // late: its tick is done, but the actuators still get the setpoint when it arrives
    const int i = channel_leg - 1;
    if (m.tick > late_tick_[i]) late_setpoint_[i] = JointValues{m.d1, m.d2, m.theta}, late_tick_[i] = m.tick;
  }
  if (Pending* p = pending_for(m.tick)) p->joints[channel_leg - 1] = JointValues{m.d1, m.d2, m.theta};
}

void VehicleNode::on_body(const body_state_t& b) {
  if (!finite_all(b.position, 3) || !finite_all(b.euler, 3) || !std::isfinite(b.t)) {
    ++counters_.rejected;
    return;
  }
  bool new_run = false;
  if (b.tick <= last_tick_) {
    // a fresh supervisor starts again at tick 1; anything else is a duplicate or out of order
    if (b.tick != 1) {
      ++counters_.rejected;
      return;
    }
    new_run = true;
  } else if (b.tick < 1 || (last_tick_ > 0 && b.tick > last_tick_ + kMaxAhead)) {
    ++counters_.rejected;
    return;
  }
  Pending p;
  if (!new_run) {
    auto it = pending_.find(b.tick);
    if (it != pending_.end()) p = it->second;
    pending_.erase(pending_.begin(), pending_.upper_bound(b.tick));
  } else {
    p = restart_;
    pending_.clear();
    model_.reset();
    last_pose_.reset();
  }
  restart_ = Pending{};
  Pose pose;
  pose.position = Vec3(b.position[0], b.position[1], b.position[2]);
  pose.roll = b.euler[0], pose.pitch = b.euler[1], pose.yaw = b.euler[2];
  // LEG_COMMAND's flag first; without it (missed), a jump of the body back to the init pose
  bool reset = p.reset || new_run;
  if (!reset && last_pose_ && looks_like_reset(*last_pose_, pose)) reset = true;
  resets_ += reset;
  for (int i = 0; i < kNumLegs; ++i) {
    if (!p.joints[i] && late_setpoint_[i]) p.joints[i] = late_setpoint_[i];  // a late setpoint, applied now
    late_setpoint_[i].reset();
    silent_ += !p.joints[i].has_value();
  }
  const VehicleSnapshot s = model_.step(pose, p.joints, reset);
  last_pose_ = pose;
  last_tick_ = b.tick;
  if (s.max_slip > max_slip_) max_slip_ = s.max_slip;
  last_ = s;
  if (publish(lcm_, "VEHICLE_STATE", make_vehicle_state(s, b.tick, b.t, clock_()))) ++published_;
  if (opt_.acknowledge) {
    tick_ack_t a{};
    a.utime = clock_();
    a.tick = b.tick;
    set_text(a.node, opt_.name);
    publish(lcm_, "TICK_ACK", a);
  }
}

vehicle_state_t make_vehicle_state(const VehicleSnapshot& s, int64_t tick, double t, int64_t utime) {
  vehicle_state_t m{};
  m.utime = utime;
  m.tick = tick;
  m.t = t;
  for (int i = 0; i < kNumLegs; ++i) {
    m.joints[i][0] = s.joints[i].d1;
    m.joints[i][1] = s.joints[i].d2;
    m.joints[i][2] = s.joints[i].theta;
    m.controller_alive[i] = s.alive[i];
    for (int j = 0; j < 3; ++j) {
      m.foot_earth[i][j] = s.foot_earth[i][j];
      m.touchdown[i][j] = s.touchdown[i][j];  // NaN when not in contact
    }
    m.contact[i] = s.contact[i];
    m.slip[i] = s.slip[i];
  }
  m.max_slip = s.max_slip;
  return m;
}

}  // namespace asv
