// A restarted supervisor (docs/fault_tolerance.md "Supervisor restart"). LCM keeps nothing, so no
// state may live in the supervisor alone: its last BODY_STATE and LEG_COMMAND are held by the
// recorder (recorder/src/held_state.cpp), which re-sends them on REBUILD_HELD when asked on
// REBUILD_REQUEST, and each leg's own state comes from the leg, which keeps publishing it while it
// holds on silence. From these the new process rebuilds WalkSupervisor (WalkSupervisor::restore,
// core/src/walk_restore.cpp), the active command and the scenario position, holds every leg until
// each foot stands, and walks on with the planned resume of a containment (the FTL chain kept).
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "asv/leg_phase.hpp"
#include "asv/messages.hpp"
#include "asv/process.hpp"
#include "asv/rebuild_request_t.hpp"
#include "asv/input_checks.hpp"
#include "asv/supervisor_node.hpp"

namespace asv {

namespace {
constexpr int64_t kAskEveryUs = 100000;  // a request unanswered for 100 ms is sent again

Vec3 vec3(const double (&v)[3]) { return Vec3(v[0], v[1], v[2]); }

// The trajectory state a leg reported, checked as every leg state is (check_leg_state), at any tick.
std::optional<FootState> foot_state_of(int leg, const leg_state_t& m, std::string* why) {
  return check_leg_state(leg, leg_state_sample(m), INT64_MAX, 0, why);
}
}  // namespace

void SupervisorNode::subscribe_rebuild() {
  subs_.on<held_state_t>("REBUILD_HELD", [this](const held_state_t& h, const std::string&) {
    // the answer to our request, from a participant of the set (the recorder is awaited)
    const std::string holder = get_text(h.holder);
    bool known = false;
    for (const auto& n : opt_.ack_nodes) known = known || n == holder;
    for (const auto& n : opt_.wait_for) known = known || n == holder;
    if (held_ || rebuild_seq_ == 0 || h.request_seq != rebuild_seq_ || get_text(h.requester) != opt_.name || !known) {
      ++counters_.rejected;
      return;
    }
    held_ = h;
  });
}

void SupervisorNode::rebuild_leg_state(int leg, const leg_state_t& m) {
  // the content checks of every leg state (input_checks.hpp); the tick checks wait for the rebuilt tick
  const InputVerdict v = check_leg_state_message(m, leg, InputContext{opt_.walk.dt, clock_()});
  if (!v.ok()) {
    counters_.reject(v.reason);
    return;
  }
  std::string why;
  if (!foot_state_of(leg, m, &why)) {
    ++counters_.rejected;
    return;
  }
  auto& slot = rebuild_legs_[leg - 1];
  if (!slot || m.tick >= slot->tick) slot = m;  // the newest (a holding leg repeats its last tick)
}

std::string SupervisorNode::rebuild_missing() const {
  std::string s;
  if (!held_) s = "REBUILD_HELD (the recorder's held BODY_STATE and LEG_COMMAND)";
  for (int leg = 1; leg <= kNumLegs; ++leg)
    if (!rebuild_legs_[leg - 1]) s += (s.empty() ? "" : ", ") + leg_state_channel(leg);
  return s;
}

bool SupervisorNode::rebuild_step() {
  const int64_t now = monotonic_us();
  if (rebuild_began_us_ < 0) rebuild_began_us_ = now;
  // asv_sim asks once (its answer comes within the same drain); the process set every 100 ms
  if (!held_ && (rebuild_seq_ == 0 || (!opt_.external_clock && now - rebuild_asked_us_ >= kAskEveryUs))) {
    rebuild_request_t r{};
    r.utime = clock_();
    set_text(r.process, opt_.name);
    r.pid = opt_.external_clock ? 0 : static_cast<int32_t>(::getpid());
    r.seq = ++rebuild_seq_;
    publish(lcm_, "REBUILD_REQUEST", r);
    rebuild_asked_us_ = now;
  }
  if (!rebuild_missing().empty()) {
    if (!opt_.external_clock && opt_.rebuild_timeout_us > 0 && now - rebuild_began_us_ > opt_.rebuild_timeout_us)
      fail("restart: cannot rebuild within " + std::to_string(opt_.rebuild_timeout_us / 1000) + " ms: no " +
           rebuild_missing());
    return false;
  }
  rebuild_now();
  return !failed();
}

void SupervisorNode::rebuild_now() {
  const held_state_t& h = *held_;
  if (!h.have_body_state && !h.have_leg_command) {
    // nothing held: either the supervisor died before its first tick (the legs have no tick yet: a fresh
    // start), or the holder itself was restarted meanwhile: then the body's state is lost, and starting
    // afresh would throw the legs back to init.c (docs/fault_tolerance.md "Supervisor restart")
    int64_t newest = 0;
    for (const auto& l : rebuild_legs_) newest = std::max<int64_t>(newest, l->tick);
    if (newest > 0) {
      fail("restart: " + get_text(h.holder) +
           " holds no BODY_STATE or LEG_COMMAND (restarted itself?) but the legs "
           "are at tick " +
           std::to_string(newest) + ": the body's state is lost, cannot rebuild");
      return;
    }
    event(event_t::SEV_INFO, event_t::KIND_RUN_STARTED, 0,
          "restart: nothing held (no BODY_STATE or LEG_COMMAND was published yet): a fresh start");
    return;
  }
  const body_state_t& b = h.body_state;
  const leg_command_t& c = h.leg_command;
  // what is held must be this run's (docs/security.md): well formed, the command of the body's tick or of
  // the next, and no older than the legs' newest tick by more than one (a leg answers the command it got)
  {
    const InputContext ctx{opt_.walk.dt, clock_()};
    std::string why;
    if (h.have_body_state && !check_body_state(b, ctx).ok()) why = check_body_state(b, ctx).why;
    if (why.empty() && h.have_leg_command && !check_leg_command_message(c, ctx).ok())
      why = check_leg_command_message(c, ctx).why;
    if (why.empty() && h.have_body_state && h.have_leg_command && c.tick != b.tick && c.tick != b.tick + 1)
      why = "LEG_COMMAND tick " + std::to_string(c.tick) + " is not BODY_STATE tick " + std::to_string(b.tick) +
            " or the next";
    const int64_t held_tick = std::max<int64_t>(h.have_body_state ? b.tick : 0, h.have_leg_command ? c.tick : 0);
    int64_t legs_tick = 0;
    for (const auto& l : rebuild_legs_)
      if (l) legs_tick = std::max<int64_t>(legs_tick, l->tick);
    if (why.empty() && legs_tick > 0 && (held_tick < legs_tick - 1 || held_tick > legs_tick + 1))
      why = "held tick " + std::to_string(held_tick) + " is not the legs' tick " + std::to_string(legs_tick);
    if (!why.empty()) {
      fail("restart: the state " + get_text(h.holder) + " holds is not this run's: " + why);
      return;
    }
  }
  // the newest of the two: the LEG_COMMAND of tick c+1 when the supervisor died before its BODY_STATE
  const bool from_command = h.have_leg_command && (!h.have_body_state || c.tick > b.tick);
  WalkSnapshot s;
  const auto gait = gait_from_lcm(from_command ? c.gait : b.gait);
  if (!gait) {
    fail("restart: the held state names no gait (" + std::to_string(from_command ? c.gait : b.gait) + ")");
    return;
  }
  s.gait = *gait;
  const PerLeg<double> rel = relative_phases(opt_.walk.beta);
  if (from_command) {
    s.tick = c.tick;
    Mat4 hm;
    for (int r = 0; r < 4; ++r)
      for (int col = 0; col < 4; ++col) hm(r, col) = c.h[r][col];
    s.pose = pose_from_h(hm);
    s.period = c.period;
    for (int i = 0; i < kNumLegs; ++i) s.phase[i] = c.phase[i];
    s.body_phase = modulus_one(c.phase[0] - rel[0]);
  } else {
    s.tick = b.tick;
    s.pose.position = vec3(b.position);
    s.pose.roll = b.euler[0], s.pose.pitch = b.euler[1], s.pose.yaw = b.euler[2];
    s.period = b.period;
    s.body_phase = b.body_phase;
    if (h.have_leg_command && c.tick == b.tick)
      for (int i = 0; i < kNumLegs; ++i) s.phase[i] = c.phase[i];  // as commanded, to the bit
    else
      s.phase = leg_phases(b.body_phase, rel);
  }
  s.direction = s.period < 0.0 ? WaveDirection::Backward : WaveDirection::Forward;
  std::string legs_text;
  for (int leg = 1; leg <= kNumLegs; ++leg) {
    const leg_state_t& m = *rebuild_legs_[leg - 1];
    s.legs[leg - 1] = LegReport{*foot_state_of(leg, m, nullptr), m.tick, true};
  }
  try {
    sup_.restore(s);
  } catch (const std::invalid_argument& e) {
    fail(std::string("restart: the held state cannot be walked on from: ") + e.what());
    return;
  }

  // the active command and the scenario's position: commands of ticks up to s.tick were taken
  const double t_last = static_cast<double>(s.tick - 1) * opt_.walk.dt;
  next_command_ = 0;
  while (next_command_ < opt_.commands.size() && opt_.commands[next_command_].t <= t_last + 1e-9) ++next_command_;
  live_ = h.have_body_state && b.input_source == body_state_t::SOURCE_LIVE;
  if (!live_ && next_command_ > 0) {
    const ScenarioCommand& sc = opt_.commands[next_command_ - 1];
    const ClampResult cr = clamp_to_driver_ranges(sc.input);
    active_ = ActiveInput{cr.input, body_state_t::SOURCE_SCENARIO, sc.index + 1, cr.clamped};
    active_raw_ = sc.input;
    if (active_.input.kind == DriverInput::Kind::Reset) active_.input.kind = DriverInput::Kind::Stop;
  } else if (live_) {
    DriverInput in;
    in.kind = b.input_stop ? DriverInput::Kind::Stop : DriverInput::Kind::Motion;
    in.gait = s.gait;
    in.vx = b.input_vx, in.vy = b.input_vy, in.wz = b.input_wz;
    in.speed = b.input_speed, in.heading = b.input_heading;
    active_ = ActiveInput{in, body_state_t::SOURCE_LIVE, b.input_seq, (b.warnings & body_state_t::WARN_CLAMPED) != 0};
    active_raw_ = in;
  }
  if (h.have_body_state) clamped_ = b.clamped_commands, rejected_ = b.rejected_commands;

  // every leg holds (a foot in the air is put straight down) until each stands; then the planned
  // resume of a containment: the tripod put down short of its footholds lifts first
  sup_.begin_containment();
  restart_hold_ = true;
  rebuilt_tick_ = s.tick;
  completed_ = s.tick;
  complete_ = true;
  for (int leg = 1; leg <= kNumLegs; ++leg) {
    const leg_state_t& m = *rebuild_legs_[leg - 1];
    legs_text += (leg > 1 ? ", " : "") + std::to_string(m.tick);
  }
  event(event_t::SEV_INFO, event_t::KIND_RUN_STARTED, 0,
        "restart: rebuilt at tick " + std::to_string(s.tick) + " from " + get_text(h.holder) + "'s held " +
            (from_command ? "LEG_COMMAND" : "BODY_STATE") + " and the legs' states (ticks " + legs_text +
            "); every leg holds until it stands, then walking resumes");
}

void SupervisorNode::restart_resume_check() {
  if (det_.containment() || det_.faulty_mask() != 0 || !sup_.containment()) {
    restart_hold_ = false;  // a leg fault's containment takes over (docs/fault_tolerance.md "Recovery")
    return;
  }
  const double still = det_.config().standstill_rate;
  if (last_.rates.trans.norm() > still || last_.rates.rot.norm() > still) return;
  if (sup_.supporting_mask() != (1 << kNumLegs) - 1) return;
  restart_hold_ = false;
  sup_.resume();
  event_t e = make_event(event_t::SEV_INFO, event_t::KIND_WALKING_RESUMED, 0, opt_.name, sup_.tick(),
                         sup_.tick() * opt_.walk.dt,
                         "walking resumed after the supervisor's restart (every leg stands): the tripod of leg " +
                             std::to_string(sup_.resume_leg()) + " lifts first",
                         clock_());
  set_latency(e, rebuilt_tick_, -1);
  publish(lcm_, "EVENT", e);
}

}  // namespace asv
