// The physical plant in MuJoCo (docs/dynamics.md). Joint values of the model (models/generate.py): leg{i}_theta = θ,
// leg{i}_v = 4·d1, leg{i}_u = 5·d2; the actuators act on d1, d2, θ through gears 1/4, 1/5, 1 (actuator length =
// gear · joint value), so their controls, lengths and forces are in the thesis's actuator units.
#include "asv/mujoco_plant.hpp"
#include "asv/mujoco_terrain.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <cmath>
#include <stdexcept>

#include "asv/body_motion.hpp"

#ifndef ASV_MODEL_DIR
#define ASV_MODEL_DIR "models"
#endif

namespace asv {

std::string default_plant_model() { return std::string(ASV_MODEL_DIR) + "/asv.xml"; }

namespace {
constexpr double kPi = 3.14159265358979323846;
const char* const kJointSuffix[3] = {"_v", "_u", "_theta"};  // d1, d2, theta

Eigen::Matrix3d rotation(const Pose& p) { return homogeneous_transform(p).block<3, 3>(0, 0); }

// CPU time of this thread [s]: the plant's cost per tick, unaffected by other processes on a loaded machine
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

struct MujocoPlant::Impl {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  int root_qpos = 0, root_qvel = 0;
  std::array<std::array<int, 3>, kNumLegs> act{};  // actuator of d1, d2, theta
  std::array<std::array<int, 3>, kNumLegs> qadr{};
  std::array<int, kNumLegs> foot_geom{}, foot_site{};
  int ground = -1;
  std::array<std::array<double, 3>, kNumLegs> lead{};  // kv / kp of each actuator: velocity feed-forward [s]
  ~Impl() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
  // adds the ground's force on each foot (earth frame) from the contacts of its sphere with the ground, as the last
  // forward pass (mj_step's, or mj_forward's) found them
  void add_foot_forces(PerLeg<Vec3>& force) const {
    for (int c = 0; c < d->ncon; ++c) {
      const mjContact& con = d->contact[c];
      int foot = -1;
      for (int i = 0; i < kNumLegs; ++i)
        if (con.geom[0] == foot_geom[i] || con.geom[1] == foot_geom[i]) foot = i;
      if (foot < 0 || (con.geom[0] != ground && con.geom[1] != ground)) continue;
      mjtNum fc[6];
      mj_contactForce(m, d, c, fc);
      // fc is in the contact frame (rows of con.frame: normal, tangents), the force of geom[0] on geom[1]
      Vec3 fw = Vec3::Zero();
      for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 3; ++j) fw[j] += con.frame[3 * k + j] * fc[k];
      force[foot] += con.geom[1] == foot_geom[foot] ? fw : Vec3(-fw);
    }
  }
  void set_ctrl(const PerLeg<JointValues>& q, const PerLeg<JointValues>& rate) {
    for (int i = 0; i < kNumLegs; ++i) {
      const double v[3] = {q[i].d1, q[i].d2, q[i].theta}, r[3] = {rate[i].d1, rate[i].d2, rate[i].theta};
      for (int j = 0; j < 3; ++j) d->ctrl[act[i][j]] = v[j] + lead[i][j] * r[j];
    }
  }
};

MujocoPlant::MujocoPlant(MujocoPlantConfig config) : config_(std::move(config)), impl_(std::make_unique<Impl>()) {
  char err[1000] = "";
  std::string terrain_err;  // on a terrain: the ground plane becomes its height field (docs/terrain.md)
  impl_->m = config_.terrain ? load_model_on_terrain(config_.model_path, *config_.terrain, {}, &terrain_err)
                             : mj_loadXML(config_.model_path.c_str(), nullptr, err, sizeof err);
  if (!terrain_err.empty()) std::snprintf(err, sizeof err, "%s", terrain_err.c_str());
  if (!impl_->m)
    throw std::runtime_error(config_.model_path + ": cannot load the plant's model (MJCF): " + std::string(err));
  mjModel* m = impl_->m;
  impl_->d = mj_makeData(m);
  auto id = [&](int type, const std::string& name) {
    const int i = mj_name2id(m, type, name.c_str());
    if (i < 0)
      throw std::runtime_error(config_.model_path + ": the plant's model has no " + name +
                               " (write it with models/generate.py)");
    return i;
  };
  const int root = id(mjOBJ_JOINT, "root");
  if (m->jnt_type[root] != mjJNT_FREE) throw std::runtime_error(config_.model_path + ": joint root is not free");
  impl_->root_qpos = m->jnt_qposadr[root];
  impl_->root_qvel = m->jnt_dofadr[root];
  impl_->ground = id(mjOBJ_GEOM, "ground");
  weight_ = mj_getTotalmass(m) * std::abs(m->opt.gravity[2]);  // the ground load's unit
  for (int i = 0; i < kNumLegs; ++i) {
    const std::string leg = "leg" + std::to_string(i + 1);
    for (int j = 0; j < 3; ++j) {
      const int a = id(mjOBJ_ACTUATOR, leg + kJointSuffix[j]);
      impl_->act[i][j] = a;
      impl_->qadr[i][j] = m->jnt_qposadr[id(mjOBJ_JOINT, leg + kJointSuffix[j])];
      // a position servo: force = kp (ctrl - length) - kv length_dot; ctrl = setpoint + (kv / kp) rate
      const double kp = m->actuator_gainprm[a * mjNGAIN], kv = -m->actuator_biasprm[a * mjNBIAS + 2];
      impl_->lead[i][j] = kp > 0 ? kv / kp : 0.0;
    }
    impl_->foot_geom[i] = id(mjOBJ_GEOM, "foot" + std::to_string(i + 1));
    impl_->foot_site[i] = id(mjOBJ_SITE, "foot" + std::to_string(i + 1));
  }
  if (!(config_.dt > 0.0)) throw std::invalid_argument("MujocoPlant: dt must be > 0");
  substeps_ = std::max(1, static_cast<int>(std::ceil(config_.dt / m->opt.timestep - 1e-9)));
  m->opt.timestep = config_.dt / substeps_;  // whole steps per tick
}

MujocoPlant::~MujocoPlant() = default;

double MujocoPlant::timestep() const { return impl_->m->opt.timestep; }

double MujocoPlant::total_mass() const { return mj_getTotalmass(impl_->m); }

void MujocoPlant::reset(const Pose& pose, const PerLeg<JointValues>& q) {
  mjModel* m = impl_->m;
  mjData* d = impl_->d;
  mj_resetData(m, d);
  double* r = d->qpos + impl_->root_qpos;
  r[0] = pose.position.x(), r[1] = pose.position.y(), r[2] = pose.position.z();
  const Eigen::Quaterniond quat(rotation(pose));
  r[3] = quat.w(), r[4] = quat.x(), r[5] = quat.y(), r[6] = quat.z();
  for (int i = 0; i < kNumLegs; ++i) {
    d->qpos[impl_->qadr[i][0]] = 4.0 * q[i].d1;
    d->qpos[impl_->qadr[i][1]] = thesis::kPantographRatio * q[i].d2;
    d->qpos[impl_->qadr[i][2]] = q[i].theta;
  }
  impl_->set_ctrl(q, PerLeg<JointValues>{});
  const int n = static_cast<int>(std::llround(config_.settle / m->opt.timestep));
  for (int s = 0; s < n; ++s) mj_step(m, d);
  last_q_ = q;
  contact_ = {};
  placed_ = true;
}

plant_state_t MujocoPlant::step(const Pose& commanded, const PerLeg<JointValues>& q, int64_t tick, double t,
                                int64_t utime) {
  if (!placed_) reset(commanded, q);
  const double cpu0 = thread_cpu_seconds();
  mjModel* m = impl_->m;
  mjData* d = impl_->d;
  // the setpoints ramp from the last to these over the tick, the ramp's rate fed forward
  PerLeg<JointValues> rate, ref;
  // the ground's force on each foot: the mean over the tick's substeps of the contact forces each substep applied
  // (so their impulse over the tick is the one that moved the plant; a sample after the tick would be the force of
  // the last setpoint held, one substep's ramp behind the next tick's: docs/dynamics.md "Against the MuJoCo plant")
  PerLeg<Vec3> force;
  force.fill(Vec3::Zero());                        // (Eigen leaves a default-constructed vector uninitialised)
  PerLeg<std::array<double, 3>> actuator_force{};  // the same mean of the actuators' forces
  for (int i = 0; i < kNumLegs; ++i) {
    rate[i].d1 = (q[i].d1 - last_q_[i].d1) / config_.dt;
    rate[i].d2 = (q[i].d2 - last_q_[i].d2) / config_.dt;
    rate[i].theta = (q[i].theta - last_q_[i].theta) / config_.dt;
  }
  for (int s = 1; s <= substeps_; ++s) {
    const double f = static_cast<double>(s) / substeps_;
    for (int i = 0; i < kNumLegs; ++i) {
      ref[i].d1 = last_q_[i].d1 + f * (q[i].d1 - last_q_[i].d1);
      ref[i].d2 = last_q_[i].d2 + f * (q[i].d2 - last_q_[i].d2);
      ref[i].theta = last_q_[i].theta + f * (q[i].theta - last_q_[i].theta);
    }
    impl_->set_ctrl(ref, rate);
    mj_step(m, d);
    impl_->add_foot_forces(force);  // the forces of this substep (its forward pass, before the integration)
    for (int i = 0; i < kNumLegs; ++i)
      for (int j = 0; j < 3; ++j) actuator_force[i][j] += d->actuator_force[impl_->act[i][j]];
  }
  for (auto& f : force) f /= static_cast<double>(substeps_);
  last_q_ = q;
  mj_forward(m, d);            // positions, and the contacts of the state after the tick
  PerLeg<Vec3> contact_force;  // the forces at that state: whether a foot touches the ground at the tick's end
  contact_force.fill(Vec3::Zero());
  impl_->add_foot_forces(contact_force);
  ++ticks_;

  plant_state_t o{};
  o.utime = utime;
  o.tick = tick;
  o.t = t;
  o.substeps = substeps_;
  const double* r = d->qpos + impl_->root_qpos;
  const Eigen::Matrix3d R = Eigen::Quaterniond(r[3], r[4], r[5], r[6]).normalized().toRotationMatrix();
  for (int j = 0; j < 3; ++j) o.position[j] = r[j];
  // H = Rz(yaw) Ry(pitch) Rx(roll) (docs/conventions.md); yaw unwrapped to the commanded one's turn
  double yaw = std::atan2(R(1, 0), R(0, 0));
  yaw += 2.0 * kPi * std::round((commanded.yaw - yaw) / (2.0 * kPi));
  o.euler[0] = std::atan2(R(2, 1), R(2, 2));
  o.euler[1] = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  o.euler[2] = yaw;
  const double* v = d->qvel + impl_->root_qvel;
  for (int j = 0; j < 3; ++j) o.velocity[j] = v[j], o.omega[j] = v[3 + j];  // free joint: linear world, angular local
  for (int i = 0; i < kNumLegs; ++i)
    for (int j = 0; j < 3; ++j) {
      o.joints[i][j] = d->actuator_length[impl_->act[i][j]];
      o.actuator_force[i][j] = actuator_force[i][j] / substeps_;
    }
  o.max_slip = 0.0;
  double load = 0.0;
  for (int i = 0; i < kNumLegs; ++i) load += force[i][2];
  load /= weight_;
  min_load_ = ticks_ == 1 ? load : std::min(min_load_, load);
  max_load_ = ticks_ == 1 ? load : std::max(max_load_, load);
  for (int i = 0; i < kNumLegs; ++i) {
    const mjtNum* p = d->site_xpos + 3 * impl_->foot_site[i];
    const Vec3 foot(p[0], p[1], p[2]);
    for (int j = 0; j < 3; ++j) o.foot_earth[i][j] = foot[j], o.foot_force[i][j] = force[i][j];
    const bool in = contact_force[i].z() > config_.contact_threshold;
    if (in && !contact_[i]) touchdown_[i] = foot;
    contact_[i] = in;
    o.contact[i] = in;
    o.slip[i] = in ? std::hypot(foot.x() - touchdown_[i].x(), foot.y() - touchdown_[i].y()) : 0.0;
    o.max_slip = std::max(o.max_slip, o.slip[i]);
  }
  const Eigen::Matrix3d Rc = rotation(commanded);
  o.position_error = (Vec3(r[0], r[1], r[2]) - commanded.position).norm();
  o.attitude_error = Eigen::AngleAxisd(Rc.transpose() * R).angle();
  // the tilt from the attitude the supervisor commands: on level ground its z axis is the vertical (roll and pitch
  // are exactly 0 there); on a slope the body is meant to lean with the support plane (docs/terrain.md)
  o.tilt = std::acos(std::clamp(R.col(2).dot(Rc.col(2)), -1.0, 1.0));
  o.tipped = o.tilt > config_.tip_limit;
  max_slip_ = std::max(max_slip_, o.max_slip);
  max_pos_err_ = std::max(max_pos_err_, o.position_error);
  max_att_err_ = std::max(max_att_err_, o.attitude_error);
  ever_tipped_ = ever_tipped_ || o.tipped;
  step_seconds_ += thread_cpu_seconds() - cpu0;
  return o;
}

}  // namespace asv
