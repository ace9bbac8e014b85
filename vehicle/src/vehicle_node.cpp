#include "asv/vehicle_node.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "asv/body_motion.hpp"
#include "asv/event_t.hpp"
#include "asv/input_checks.hpp"
#include "asv/fault_kinds.hpp"
#include "asv/foot_load.hpp"
#include "asv/ground_contact.hpp"
#include "asv/messages.hpp"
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
      model_(opt_.model),
      ticks_(
          [] {
            Ticks::Config c;
            c.release = TickRelease::kAtHead;  // a missing leg state: that controller is silent
            c.fresh_run_at_tick_one = true;    // a fresh supervisor starts again at tick 1
            c.max_ahead = kMaxAhead;
            c.max_pending = kMaxPending;
            return c;
          }(),
          [this](const Ticks::Tick& t) { on_tick(t); }),
      fit_([this] {
        RigidFitConfig c;
        c.ground_z = opt_.model.ground_z;
        c.terrain = opt_.model.terrain;
        return c;
      }()) {
  subs_.on<leg_command_t>("LEG_COMMAND", [this](const leg_command_t& m, const std::string&) { on_command(m); });
  for (int leg = 1; leg <= kNumLegs; ++leg)
    subs_.on<leg_state_t>(leg_state_channel(leg),
                          [this, leg](const leg_state_t& m, const std::string&) { on_leg(m, leg); });
  subs_.on<body_state_t>("BODY_STATE", [this](const body_state_t& b, const std::string&) { on_body(b); });
  if (opt_.command_key)  // authenticated commands (command_auth.hpp): CAN_FAULT_INJECT signed only
    auth_ = std::make_unique<CommandGate>(
        opt_.command_key, counters_,
        [this](const std::string& text) {
          publish(lcm_, "EVENT",
                  make_event(event_t::SEV_WARNING, event_t::KIND_COMMAND_REJECTED, 0, opt_.name, last_tick(), 0.0, text,
                             clock_()));
        },
        clock_);
  subscribe_command<can_fault_inject_t>(subs_, auth_.get(), "CAN_FAULT_INJECT",
                                        [this](const can_fault_inject_t& m) { on_can_fault(m); });
  if (opt_.dynamics_loads)  // the load frames from the dynamics estimate (vehicle_dynamics_loads.cpp)
    subs_.on<dynamics_t>("DYNAMICS", [this](const dynamics_t& d, const std::string&) { dynamics_ = d; });
  if (opt_.plant == "mujoco")
    plant_ = std::make_unique<MujocoPlant>(opt_.plant_config);
  else if (opt_.plant != "kinematic")
    throw std::invalid_argument("plant '" + opt_.plant + "' is not kinematic or mujoco");
}

VehicleNode::~VehicleNode() = default;

void VehicleNode::count(TickAdmit a) {
  // a state or command for a tick already done is late; one out of the window (or that made the
  // queue drop its farthest tick) is refused
  if (a == TickAdmit::kLate) ++late_;
  if (a == TickAdmit::kRefused || a == TickAdmit::kTakenEvicting) ++counters_.rejected;
}

void VehicleNode::on_command(const leg_command_t& m) {
  if (!m.reset) return;  // only the reset flag matters to the vehicle
  // hostile input (input_checks.hpp; docs/security.md): a reset only from a command a leg would take
  if (!admit(counters_, check_leg_command_message(m, InputContext{0.0, clock_()})) ||
      !leg_tick_command(m, 1, m.dt, nullptr))
    return;
  TickAdmit a;
  if (bool* reset = ticks_.side(m.tick, &a)) *reset = true;
  count(a);
}

void VehicleNode::on_leg(const leg_state_t& m, int channel_leg) {
  if (!admit(counters_, check_leg_state_message(m, channel_leg, InputContext{dt_, clock_()}))) return;
  const double q[3] = {m.d1, m.d2, m.theta};
  if (m.leg != channel_leg || !finite_all(q, 3)) {
    ++counters_.rejected;  // not a setpoint: the actuators of that leg hold
    return;
  }
  // a late state (its tick is done) is still applied, in the next tick
  const Setpoint sp{JointValues{m.d1, m.d2, m.theta}, static_cast<SubPhase>(m.sub_phase)};
  count(ticks_.part(static_cast<std::size_t>(channel_leg - 1), m.tick, sp, leg_state_finite(m)));
}

void VehicleNode::on_body(const body_state_t& b) {
  // hostile input (input_checks.hpp; docs/security.md); a fresh run's tick 1 is newer than the last
  // head (a replayed tick 1 is older)
  if (!admit(counters_, check_body_state(b, InputContext{dt_, clock_()}))) return;
  if (dt_ <= 0.0) dt_ = b.dt;
  if (b.tick == 1 && ticks_.last_tick() >= 1 && b.utime < last_head_utime_)
    return counters_.reject(input_rejections_t::REASON_TICK_OLD);
  if (b.tick > ticks_.last_tick()) last_head_utime_ = std::max(last_head_utime_, b.utime);
  if (!finite_all(b.position, 3) || !finite_all(b.euler, 3) || !std::isfinite(b.t)) {
    ++counters_.rejected;
    return;
  }
  // a duplicate, out of order or far ahead (tick 1 again: a fresh supervisor's run)
  if (ticks_.head(b.tick, b) == TickAdmit::kRefused) ++counters_.rejected;
}

void VehicleNode::on_tick(const Ticks::Tick& t) {
  const body_state_t& b = *t.head;
  if (t.fresh_run) {
    model_.reset();
    last_pose_.reset();
    sub_phase_.fill(std::nullopt);
  }
  Pose pose;
  pose.position = Vec3(b.position[0], b.position[1], b.position[2]);
  pose.roll = b.euler[0], pose.pitch = b.euler[1], pose.yaw = b.euler[2];
  // LEG_COMMAND's flag first; without it (missed), a jump of the body back to the init pose
  bool reset = *t.side || t.fresh_run;
  if (!reset && last_pose_ && looks_like_reset(*last_pose_, pose)) reset = true;
  resets_ += reset;
  PerLeg<std::optional<JointValues>> joints{};
  for (int i = 0; i < kNumLegs; ++i) {
    // this tick's setpoint, else a late one (applied now), else none: the actuators hold
    const Setpoint* q = t.part[i] ? t.part[i] : t.late[i];
    if (q) joints[i] = q->q, sub_phase_[i] = q->sub_phase;
    silent_ += !q;
  }
  if (on_bus_)
    for (int i = 0; i < kNumLegs; ++i)  // the plant moves on the actuators
      if (boards_[i]) joints[i] = boards_[i]->board.position();
  const VehicleSnapshot s = model_.step(pose, joints, reset);
  set_board_loads(s, pose, b.tick);
  last_pose_ = pose;
  if (s.max_slip > max_slip_) max_slip_ = s.max_slip;
  last_ = s;
  if (publish(lcm_, "VEHICLE_STATE", make_vehicle_state(s, b.tick, b.t, clock_()))) ++published_;
  if (opt_.model.terrain)  // the feet on the true terrain (docs/terrain.md)
    publish(lcm_, "GROUND_CONTACT", make_ground_contact(s, *opt_.model.terrain, b.tick, b.t, clock_()));
  step_fit(s, pose, reset, b);
  if (plant_) {  // the physical plant on the same (held) joints: PLANT_STATE before TICK_ACK (docs/dynamics.md)
    if (reset) plant_->reset(pose, s.joints);
    publish(lcm_, "PLANT_STATE", plant_->step(pose, s.joints, b.tick, b.t, clock_()));
  }
  if (opt_.acknowledge) {
    publish(lcm_, "TICK_ACK", make_tick_ack(b.tick, opt_.name, clock_()));
  }
}

void VehicleNode::step_fit(const VehicleSnapshot& s, const Pose& pose, bool reset, const body_state_t& b) {
  // a reset moves the body and every foot back to init.c's stance: the ground points start again
  if (reset) fit_.reset();
  const RigidFitSnapshot f = fit_.step(s.foot_body, s.contact, s.foot_earth, sub_phase_, pose);
  if (f.fitted) {
    max_fit_position_error_ = std::max(max_fit_position_error_, f.position_error.norm());
    max_fit_rotation_error_ = std::max(max_fit_rotation_error_, f.rotation_error);
    max_strain_ = std::max(max_strain_, f.max_strain);
  } else {
    ++unfitted_ticks_;
  }
  last_fit_ = f;
  publish(lcm_, "VEHICLE_FIT", make_vehicle_fit(f, b.tick, b.t, clock_()));
}

void VehicleNode::set_board_loads(const VehicleSnapshot& s, const Pose& pose, int64_t tick) {
  if (!on_bus_) return;
  if (opt_.dynamics_loads && apply_dynamics_loads(tick)) return;  // the dynamics estimate's loads
  const VerticalLoads v =
      vertical_foot_loads(s.foot_earth, s.contact, pose.position, thesis::kVehicleMass * thesis::kGravity);
  const Eigen::Matrix3d r = homogeneous_transform(pose).block<3, 3>(0, 0);
  for (int i = 0; i < kNumLegs; ++i) {
    if (!boards_[i]) continue;
    const Vec3 f_body = r.transpose() * Vec3(0.0, 0.0, v.normal[i]);  // the ground's push, in the body frame
    const ActuatorLoads a = actuator_loads(i + 1, s.joints[i], f_body);
    legbus::Load l;
    l.f_d1 = a.f_d1, l.f_d2 = a.f_d2, l.torque_theta = a.tau_theta;
    boards_[i]->board.set_load(l);
  }
}

void VehicleNode::attach_bus(int leg, legbus::Bus* bus, const legbus::ActuatorBoardConfig& config) {
  legbus::ActuatorBoardConfig c = config;
  c.leg = leg;
  const JointValues q0 = initial_joints(leg);  // init.c's stance, where the plant starts (VehicleModel::reset)
  on_bus_ = true;
  boards_[leg - 1] = std::make_unique<Board>(
      Board{bus, legbus::ActuatorBoard(c, q0), c, legbus::Babbler(static_cast<uint32_t>(kDefaultBabbleId), c.bitrate)});
}

// ------------------------------------------------------------------------------ the leg bus's faults

void VehicleNode::on_can_fault(const can_fault_inject_t& m) {
  std::string why;
  // hostile input (input_checks.hpp): a source without its NUL; refusals as rate-limited EVENTs
  if (!text_terminated(m.source)) return counters_.reject(input_rejections_t::REASON_BAD_TEXT);
  if (!opt_.allow_fault_injection) {
    counters_.reject(input_rejections_t::REASON_NOT_PERMITTED);
    if (!refusal_events_.allow(clock_())) return;
    why = "CAN_FAULT_INJECT from '" + get_text(m.source) + "' ignored: started without --allow-fault-injection";
  } else if (inject_can_fault(m, &why)) {
    return;
  } else {
    ++counters_.rejected;
  }
  publish(lcm_, "EVENT",
          make_event(event_t::SEV_WARNING, event_t::KIND_FAULT_INJECTED, m.leg, opt_.name, last_tick(), 0.0, why,
                     clock_()));
}

bool VehicleNode::inject_can_fault(const can_fault_inject_t& m, std::string* why) {
  auto refuse = [&](const std::string& text) {
    if (why) *why = "CAN_FAULT_INJECT refused: " + text;
    return false;
  };
  if (m.leg < 1 || m.leg > kNumLegs) return refuse("leg " + std::to_string(m.leg) + " is not 1..6");
  if (!boards_[m.leg - 1]) return refuse("no actuator board of leg " + std::to_string(m.leg) + " (no leg bus)");
  if (m.kind < can_fault_inject_t::KIND_CLEAR || m.kind > can_fault_inject_t::KIND_BUSOFF)
    return refuse("kind " + std::to_string(m.kind) + " is not a CAN fault (0 clear .. 6 bus-off)");
  if (!std::isfinite(m.duration_s) || m.duration_s < 0.0 || m.duration_s > kMaxCanFaultDuration)
    return refuse("duration_s " + std::to_string(m.duration_s) + " is not 0..3600 s");
  if (m.kind == can_fault_inject_t::KIND_STUCK && (m.joint < 0 || m.joint > 2))
    return refuse("joint " + std::to_string(m.joint) + " is not 0 (d1), 1 (d2) or 2 (theta)");
  if (m.kind == can_fault_inject_t::KIND_CORRUPT && !(m.fraction >= 0.0 && m.fraction <= 1.0))
    return refuse("fraction " + std::to_string(m.fraction) + " is not 0..1");
  if (m.kind == can_fault_inject_t::KIND_CORRUPT && m.seed < 0) return refuse("seed must be >= 0");
  if ((m.kind == can_fault_inject_t::KIND_BABBLE || m.kind == can_fault_inject_t::KIND_BUSOFF) && !(m.duration_s > 0))
    return refuse("a babble or a bus-off needs a duration_s > 0");
  if (m.kind == can_fault_inject_t::KIND_BABBLE && (m.id < 0 || m.id > 0x7FF))
    return refuse("id " + std::to_string(m.id) + " is not an 11-bit identifier 0..2047");
  can_faults_.push_back(m);
  return true;
}

void VehicleNode::apply_can_faults(int64_t now_us) {
  for (const can_fault_inject_t& m : can_faults_) {
    Board& b = *boards_[m.leg - 1];
    out_.clear();
    legbus::BoardFaultSpec spec;
    spec.duration = m.duration_s;
    switch (m.kind) {
      case can_fault_inject_t::KIND_CLEAR:
        b.board.clear_faults(out_);
        b.babbler.stop();
        break;
      case can_fault_inject_t::KIND_BABBLE:
        b.babbler = legbus::Babbler(static_cast<uint32_t>(m.id), b.config.bitrate);
        b.babbler.start(1e-6 * static_cast<double>(now_us), m.duration_s);
        break;
      default:
        spec.kind = m.kind == can_fault_inject_t::KIND_SILENCE   ? legbus::BoardFault::kSilence
                    : m.kind == can_fault_inject_t::KIND_STUCK   ? legbus::BoardFault::kStuck
                    : m.kind == can_fault_inject_t::KIND_CORRUPT ? legbus::BoardFault::kCorrupt
                    : m.kind == can_fault_inject_t::KIND_STALE   ? legbus::BoardFault::kStale
                                                                 : legbus::BoardFault::kBusOff;
        spec.joint = m.joint;
        spec.fraction = m.fraction;
        spec.seed = static_cast<uint64_t>(m.seed);
        b.board.inject(spec, out_);
        break;
    }
    for (const auto& f : out_) b.bus->send(f);
    ++can_faults_applied_;
  }
  can_faults_.clear();
}

void VehicleNode::service_bus() {
  for (int leg = 1; leg <= kNumLegs; ++leg) service_bus(leg);
}

void VehicleNode::service_bus(int leg) {
  auto& b = boards_[static_cast<std::size_t>(leg - 1)];
  if (!b) return;
  arrived_.clear();
  b->bus->receive(arrived_);
  for (const auto& d : arrived_) {
    out_.clear();
    b->board.on_frame(d.frame, out_);
    for (const auto& f : out_) b->bus->send(f);
  }
}

void VehicleNode::bus_advance(int64_t now_us) {
  for (auto& b : boards_) {
    if (!b) continue;
    out_.clear();
    b->board.advance(now_us, out_);
    for (const auto& f : out_) b->bus->send(f);
  }
  if (!can_faults_.empty() && (tick_start_ || !opt_.can_faults_at_tick_start)) apply_can_faults(now_us);
  // a babbling node keeps its bus busy until the end of this tick (or of its flood)
  const double now = 1e-6 * static_cast<double>(now_us);
  for (auto& b : boards_) {
    if (!b || !b->babbler.active(now)) continue;
    out_.clear();
    b->babbler.fill(now, now + b->config.tick, out_);
    for (const auto& f : out_) b->bus->send(f);
  }
}

void VehicleNode::begin_tick(int64_t now_us) {
  tick_start_ = true;
  bus_advance(now_us);
  tick_start_ = false;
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

vehicle_fit_t make_vehicle_fit(const RigidFitSnapshot& s, int64_t tick, double t, int64_t utime) {
  vehicle_fit_t m{};
  m.utime = utime;
  m.tick = tick;
  m.t = t;
  m.fitted = s.fitted;
  m.feet = static_cast<int8_t>(s.feet);
  const double euler[3] = {s.pose.roll, s.pose.pitch, s.pose.yaw};
  for (int j = 0; j < 3; ++j) {
    m.position[j] = s.pose.position[j];
    m.euler[j] = euler[j];
    m.position_error[j] = s.position_error[j];
    m.euler_error[j] = s.euler_error[j];
  }
  m.position_error_norm = s.position_error.norm();
  m.rotation_error = s.rotation_error;
  for (int i = 0; i < kNumLegs; ++i) {
    m.used[i] = s.used[i];
    for (int j = 0; j < 3; ++j) m.touchdown[i][j] = s.touchdown[i][j];
    m.strain[i] = s.strain[i];
  }
  m.max_strain = s.max_strain;
  return m;
}

}  // namespace asv
