#include "asv/messages.hpp"

#include <cmath>

#include "asv/body_state_t.hpp"
#include "asv/lcm_glue.hpp"

namespace asv {

namespace {
template <std::size_t N>
void put(double (&dst)[N], const Vec3& v) {
  static_assert(N == 3);
  dst[0] = v.x(), dst[1] = v.y(), dst[2] = v.z();
}
Vec3 get(const double (&src)[3]) { return Vec3(src[0], src[1], src[2]); }
bool finite3(const double (&v)[3]) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }
void put4(double (&dst)[4][4], const Mat4& m) {
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) dst[i][j] = m(i, j);
}
bool get4(const double (&src)[4][4], Mat4& m) {
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      if (!std::isfinite(src[i][j])) return false;
      m(i, j) = src[i][j];
    }
  return true;
}
}  // namespace

// BODY_STATE's gait: driver_command_t's codes, and body_state_t::GAIT_CREEP for the creep gait (docs/creep.md)
int8_t to_lcm(Gait g) {
  if (g == Gait::Creep) return body_state_t::GAIT_CREEP;
  return g == Gait::Ftl ? driver_command_t::GAIT_FTL : driver_command_t::GAIT_WAVE;
}

std::optional<Gait> gait_from_lcm(int8_t g) {
  if (g == driver_command_t::GAIT_WAVE) return Gait::Wave;
  if (g == driver_command_t::GAIT_FTL) return Gait::Ftl;
  return std::nullopt;
}

int8_t to_lcm(WorkingVolumeMode m) {
  return m == WorkingVolumeMode::Full ? leg_command_t::WV_FULL : leg_command_t::WV_CONSTRAINED;
}

std::optional<WorkingVolumeMode> working_volume_from_lcm(int8_t m) {
  if (m == leg_command_t::WV_CONSTRAINED) return WorkingVolumeMode::Constrained;
  if (m == leg_command_t::WV_FULL) return WorkingVolumeMode::Full;
  return std::nullopt;
}

leg_command_t make_leg_command(const SupervisorTick& tk, const WalkSupervisor& sup, int64_t utime) {
  leg_command_t m{};
  m.utime = utime;
  m.tick = tk.tick;
  m.t = tk.t;
  m.dt = sup.config().dt;
  m.gait = to_lcm(command_gait(tk.gait));  // the legs of the creep gait walk by the FTL rules
  m.working_volume = to_lcm(sup.config().working_volume);
  m.reset = tk.reset;
  put4(m.h, tk.h);
  put4(m.invh, tk.invh);
  put(m.trans_rate, tk.rates.trans);
  put(m.rot_rate, tk.rates.rot);
  m.period = tk.period;
  for (int i = 0; i < kNumLegs; ++i) {
    const LegReport& r = sup.leg(i + 1);
    m.phase[i] = tk.phase[i];
    m.order[i] = tk.rebuild[i]    ? leg_command_t::ORDER_REBUILD
                 : tk.containment ? leg_command_t::ORDER_HOLD
                                  : leg_command_t::ORDER_WALK;
    put(m.follow_target[i], tk.follow_target[i]);
    m.echo_valid[i] = r.valid;
    m.echo_tick[i] = r.tick;
    m.echo_sub_phase[i] = static_cast<int8_t>(r.state.sub);
    put(m.echo_foot_earth[i], r.state.foot_earth);
    put(m.echo_foot_target[i], r.state.target);
    put(m.echo_foothold[i], r.state.foothold);
    put(m.echo_old_foothold[i], r.state.old_foothold);
  }
  return m;
}

std::optional<LegTickCommand> leg_tick_command(const leg_command_t& m, int leg, double dt, std::string* why) {
  auto fail = [&](const std::string& w) -> std::optional<LegTickCommand> {
    if (why) *why = w;
    return std::nullopt;
  };
  const int i = leg - 1;
  if (i < 0 || i >= kNumLegs) return fail("leg out of range");
  LegTickCommand c;
  c.tick = m.tick;
  const auto gait = gait_from_lcm(m.gait);
  if (!gait) return fail("gait " + std::to_string(m.gait) + " is not GAIT_WAVE (1) or GAIT_FTL (2)");
  c.gait = *gait;
  const auto wv = working_volume_from_lcm(m.working_volume);
  if (!wv) return fail("working_volume " + std::to_string(m.working_volume) + " is not 0 or 1");
  c.working_volume = *wv;
  c.reset = m.reset;
  if (!get4(m.h, c.h) || !get4(m.invh, c.invh)) return fail("h/invh not finite");
  if (!finite3(m.trans_rate) || !finite3(m.rot_rate)) return fail("body rates not finite");
  c.rates.trans = get(m.trans_rate);
  c.rates.rot = get(m.rot_rate);
  if (std::isnan(m.period) || m.period == 0.0) return fail("period is NaN or 0");
  if (!std::isfinite(m.phase[i]) || m.phase[i] < 0.0 || m.phase[i] >= 1.0) return fail("phase outside [0, 1)");
  c.period = m.period;
  c.phase = m.phase[i];
  if (m.order[i] != leg_command_t::ORDER_WALK && m.order[i] != leg_command_t::ORDER_HOLD &&
      m.order[i] != leg_command_t::ORDER_REBUILD)
    return fail("order " + std::to_string(m.order[i]) + " is not ORDER_WALK (0), ORDER_HOLD (1) or ORDER_REBUILD (2)");
  c.hold = m.order[i] != leg_command_t::ORDER_WALK;
  c.rebuild = m.order[i] == leg_command_t::ORDER_REBUILD;
  c.follow_target = get(m.follow_target[i]);
  if (i >= 2 && !finite3(m.follow_target[i])) return fail("follow_target not finite");
  c.dt = m.dt > 0.0 && std::isfinite(m.dt) ? m.dt : dt;
  if (m.echo_valid[i]) {
    const int8_t s = m.echo_sub_phase[i];
    if (s < 0 || s > 3 || !finite3(m.echo_foot_earth[i]) || !finite3(m.echo_foot_target[i]) ||
        !finite3(m.echo_foothold[i]) || !finite3(m.echo_old_foothold[i]))
      return fail("echoed leg state invalid");
    FootState e;
    e.sub = static_cast<SubPhase>(s);
    e.foot_earth = get(m.echo_foot_earth[i]);
    e.foot_body = transform_point(c.invh, e.foot_earth);  // with the command's inverse; refreshed by the tick anyway
    e.target = get(m.echo_foot_target[i]);
    e.foothold = get(m.echo_foothold[i]);
    e.old_foothold = get(m.echo_old_foothold[i]);
    c.echo = e;
  }
  return c;
}

leg_state_t make_leg_state(int leg, const LegTickResult& r, int64_t tick, double t, int8_t mode, int64_t utime) {
  leg_state_t m{};
  m.utime = utime;
  m.tick = tick;
  m.t = t;
  m.leg = static_cast<int8_t>(leg);
  m.sub_phase = static_cast<int8_t>(r.state.sub);
  m.mode = mode;
  put(m.foot_earth, r.state.foot_earth);
  put(m.foot_body, r.state.foot_body);
  put(m.foot_target, r.state.target);
  m.d1 = r.joints.d1;
  m.d2 = r.joints.d2;
  m.theta = r.joints.theta;
  m.linkage_closed = r.linkage.has_value();
  const double nan = std::nan("");
  m.alpha = r.linkage ? r.linkage->alpha : nan;
  m.gamma = r.linkage ? r.linkage->gamma : nan;
  put(m.knee, r.linkage ? r.linkage->knee : Vec3::Constant(nan));
  put(m.foothold, r.state.foothold);
  put(m.old_foothold, r.state.old_foothold);
  m.foothold_held = r.state.sub == SubPhase::Support;
  m.warnings = (r.outside_cwv ? leg_state_t::WARN_OUTSIDE_CWV : 0) |
               (r.beyond_limits ? leg_state_t::WARN_JOINT_LIMIT : 0) |
               (r.ik_domain_error ? leg_state_t::WARN_IK_DOMAIN : 0);
  return m;
}

bool tick_without_some_leg(const body_state_t& b) {
  return b.faulty_legs != 0 || (b.warnings & body_state_t::WARN_LEG_LATE) != 0;
}

LegStateSample leg_state_sample(const leg_state_t& m) {
  LegStateSample s;
  s.leg = m.leg;
  s.tick = m.tick;
  s.sub_phase = m.sub_phase;
  s.foot_earth = get(m.foot_earth);
  s.foot_body = get(m.foot_body);
  s.target = get(m.foot_target);
  s.foothold = get(m.foothold);
  s.old_foothold = get(m.old_foothold);
  s.joints = JointValues{m.d1, m.d2, m.theta};
  s.reports_joint_limit = (m.warnings & leg_state_t::WARN_JOINT_LIMIT) != 0;
  s.reports_ik_domain = (m.warnings & leg_state_t::WARN_IK_DOMAIN) != 0;
  s.reports_faulty = m.mode == leg_state_t::MODE_FAULTY;
  return s;
}

std::optional<DriverInput> driver_input_from(const driver_command_t& m, std::string* why) {
  auto fail = [&](const std::string& w) -> std::optional<DriverInput> {
    if (why) *why = w;
    return std::nullopt;
  };
  const auto gait = gait_from_lcm(m.gait);
  if (!gait) return fail("gait " + std::to_string(m.gait) + " is not GAIT_WAVE (1) or GAIT_FTL (2)");
  DriverInput in;
  in.gait = *gait;
  in.kind = m.reset ? DriverInput::Kind::Reset : m.stop ? DriverInput::Kind::Stop : DriverInput::Kind::Motion;
  in.vx = m.vx, in.vy = m.vy, in.wz = m.wz, in.speed = m.speed, in.heading = m.heading;
  if (!is_finite(in)) return fail("non-finite value (vx, vy, wz, speed and heading must be finite numbers)");
  return in;
}

event_t make_event(int8_t severity, int16_t kind, int8_t leg, const std::string& process, int64_t tick, double t,
                   const std::string& text, int64_t utime) {
  event_t e{};
  e.utime = utime;
  e.tick = tick;
  e.t = t;
  e.severity = severity;
  e.kind = kind;
  e.leg = leg;
  set_text(e.process, process);
  e.latency_ticks = -1;
  e.latency_s = std::nan("");
  set_text(e.text, text);
  return e;
}

tick_ack_t make_tick_ack(int64_t tick, const std::string& node, int64_t utime) {
  tick_ack_t a{};
  a.utime = utime;
  a.tick = tick;
  set_text(a.node, node);
  return a;
}

}  // namespace asv
