// The controller's dynamics model: accelerations, the inverse dynamics of the model's tree, the ZMP, the foot forces
// by the stated rule, the actuator loads and their power (dynamics.hpp; docs/dynamics.md "Forces and the ZMP in the
// controller").
#include "asv/dynamics.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "asv/body_motion.hpp"
#include "asv/foot_load.hpp"
#include "asv/stability.hpp"

namespace asv {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Non-negative normal forces with the least sum of squares that satisfy sum f = fz, sum f (x_i - zx) = 0,
// sum f (y_i - zy) = 0 (the ZMP z at the origin of `rel`): the optimum of that convex problem is the least-norm
// solution on the set of feet it loads, so every subset's least-norm solution is tried and the non-negative one with
// the least norm kept. False when none exists (the ZMP outside the feet's convex hull).
bool nonnegative_normals(const Eigen::Vector2d* rel, int n, double fz, double* f) {
  const double tol = 1e-9 * fz;
  double best = kInf;
  double cand[kNumLegs];
  for (int mask = 1; mask < (1 << n); ++mask) {
    int idx[kNumLegs], k = 0;
    for (int i = 0; i < n; ++i)
      if (mask & (1 << i)) idx[k++] = i;
    bool ok = false;
    for (int i = 0; i < n; ++i) cand[i] = 0.0;
    if (k >= 3) {
      Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
      for (int j = 0; j < k; ++j) {
        const Eigen::Vector3d a(1.0, rel[idx[j]].x(), rel[idx[j]].y());
        m += a * a.transpose();
      }
      // a degenerate subset (feet in a line) is covered by its pairs
      const double scale = m.trace();
      if (std::abs(m.determinant()) > 1e-12 * scale * scale * scale) {
        const Eigen::Vector3d lambda = m.inverse() * Eigen::Vector3d(fz, 0.0, 0.0);
        ok = true;
        for (int j = 0; j < k; ++j) {
          cand[idx[j]] = lambda.x() + lambda.y() * rel[idx[j]].x() + lambda.z() * rel[idx[j]].y();
          if (cand[idx[j]] < -tol) ok = false;
        }
      }
    } else if (k == 2) {  // the ZMP on the segment between the two feet
      const Eigen::Vector2d a = rel[idx[0]], b = rel[idx[1]];
      const Eigen::Vector2d ab = b - a;
      const double len = ab.norm();
      if (len > 1e-9 && std::abs(a.x() * b.y() - a.y() * b.x()) <= 1e-9 * len) {
        const double t = -a.dot(ab) / (len * len);  // the ZMP at a + t (b - a)
        if (t >= -1e-9 && t <= 1.0 + 1e-9) {
          cand[idx[0]] = fz * (1.0 - t), cand[idx[1]] = fz * t;
          ok = true;
        }
      }
    } else if (rel[idx[0]].norm() <= 1e-9) {  // one foot, under the ZMP
      cand[idx[0]] = fz;
      ok = true;
    }
    if (!ok) continue;
    double s = 0.0;
    for (int i = 0; i < n; ++i) s += cand[i] * cand[i];
    if (s < best) {
      best = s;
      for (int i = 0; i < n; ++i) f[i] = std::max(0.0, cand[i]);
    }
  }
  return best < kInf;
}

}  // namespace

GroundForces distribute_ground_forces(const PerLeg<Vec3>& feet, const PerLeg<bool>& support, const Vec3& force,
                                      const Vec3& moment, double ground_z) {
  GroundForces g;
  int idx[kNumLegs], n = 0;
  std::vector<Eigen::Vector2d> poly;
  for (int i = 0; i < kNumLegs; ++i)
    if (support[i]) idx[n++] = i, poly.emplace_back(feet[i].x(), feet[i].y());
  if (n == 0 || !(force.z() > 0.0)) {  // nothing to stand on, or nothing pressing on the ground
    g.max_friction = n == 0 ? 0.0 : kInf;
    return g;
  }
  // the ZMP: the point of the ground plane about which the wrench has no horizontal moment
  const double fz = force.z();
  g.zmp = Eigen::Vector2d((ground_z * force.x() - moment.y()) / fz, (moment.x() + ground_z * force.y()) / fz);
  g.zmp_margin = stability_margin(g.zmp, poly);
  // normal forces: about the ZMP only they balance the horizontal moments (tangential forces lie in the plane)
  Eigen::Vector2d rel[kNumLegs];
  for (int j = 0; j < n; ++j) rel[j] = poly[static_cast<std::size_t>(j)] - g.zmp;
  double fn[kNumLegs] = {};
  g.feasible = nonnegative_normals(rel, n, fz, fn);
  g.spanned = convex_hull(poly).size() >= 3;
  if (!g.feasible) {  // the least-norm distribution: with spanning feet some foot would have to pull
    Eigen::MatrixXd a(3, n);
    for (int j = 0; j < n; ++j) a.col(j) = Eigen::Vector3d(1.0, rel[j].x(), rel[j].y());
    const Eigen::VectorXd s = a.completeOrthogonalDecomposition().solve(Eigen::Vector3d(fz, 0.0, 0.0));
    for (int j = 0; j < n; ++j) {
      fn[j] = s[j];
      if (s[j] < 0.0 && g.spanned) g.pulling_mask |= 1 << idx[j];
    }
  }
  // tangential forces: minimise sum |f_t|^2 / f_n, i.e. f_t,i = f_n,i (u + w z x r_i) about the normal forces'
  // centroid p (Lagrange): u carries the horizontal force, w the moment about the vertical through p
  double w_sum = 0.0;
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  for (int j = 0; j < n; ++j) {
    const double w = std::max(fn[j], 0.0);
    w_sum += w, p += w * poly[static_cast<std::size_t>(j)];
  }
  Eigen::Vector2d u = Eigen::Vector2d::Zero();
  double spin = 0.0;
  if (w_sum > 0.0) {
    p /= w_sum;
    u = Eigen::Vector2d(force.x(), force.y()) / w_sum;
    const double mz = moment.z() - (p.x() * force.y() - p.y() * force.x());
    double iz = 0.0;
    for (int j = 0; j < n; ++j) iz += std::max(fn[j], 0.0) * (poly[static_cast<std::size_t>(j)] - p).squaredNorm();
    if (iz > 1e-12 * w_sum) spin = mz / iz;
  }
  for (int j = 0; j < n; ++j) {
    const int i = idx[j];
    const double w = std::max(fn[j], 0.0);
    const Eigen::Vector2d r = poly[static_cast<std::size_t>(j)] - p;
    const Eigen::Vector2d ft = w * (u + spin * Eigen::Vector2d(-r.y(), r.x()));
    g.force[i] = Vec3(ft.x(), ft.y(), fn[j]);
    const double t = ft.norm();
    g.friction[i] = fn[j] > 0.0 ? t / fn[j] : (t > 0.0 ? kInf : 0.0);
    g.max_friction = std::max(g.max_friction, g.friction[i]);
  }
  return g;
}

Vec3 joint_accelerations(int leg, const JointValues& q, const Vec3& qd, const Vec3& foot_accel_body) {
  // foot in leg coordinates: x = hx +- 5 d2, y = hy + a s + l4 c, z = hz + l4 s - a c, a = 5 L3 + 4 d1 (eqs.
  // 3.40-3.42); the velocity product terms Jdot qd come from d1 and theta only
  const Vec3 at = forward_kinematics(leg, q);
  const Vec3 h = hip_position(leg);
  const double dy = at.y() - h.y(), dz = at.z() - h.z();
  const double s = std::sin(q.theta), c = std::cos(q.theta);
  const double d1d = qd.x(), thd = qd.z();
  const Vec3 jdot_qd(0.0, 8.0 * d1d * thd * c - dy * thd * thd, 8.0 * d1d * thd * s - dz * thd * thd);
  return foot_jacobian(leg, q).inverse() * (foot_accel_body - jdot_qd);
}

DynamicsModel::DynamicsModel(DynamicsConfig config) : config_(config), tree_(asv_tree()) {
  if (!(config_.filter_tau > 0.0) || !std::isfinite(config_.filter_tau))
    throw std::invalid_argument("dynamics: filter_tau " + std::to_string(config_.filter_tau) +
                                " s must be finite and > 0");
  for (int leg = 1; leg <= kNumLegs; ++leg) {
    const std::string name = "leg" + std::to_string(leg) + "_baseplate";
    dof_[leg - 1] = -1;
    for (int i = 0; i < tree_.link_count(); ++i)
      if (tree_.link(i).name == name) dof_[leg - 1] = tree_.joint_index(i);
    if (dof_[leg - 1] < 0) throw std::logic_error("dynamics: the model has no link " + name);
  }
  q_.joints = Eigen::VectorXd::Zero(tree_.joint_count());
  v_ = Eigen::VectorXd::Zero(tree_.nv());
  a_ = Eigen::VectorXd::Zero(tree_.nv());
}

const DynamicsEstimate& DynamicsModel::step(const DynamicsInput& in) {
  if (!(in.dt > 0.0)) throw std::invalid_argument("dynamics: dt " + std::to_string(in.dt) + " s must be > 0");
  if (in.reset) ticks_ = 0;
  DynamicsEstimate& o = out_;
  const double dt = in.dt;
  const Mat4 hm = homogeneous_transform(in.pose);
  const Mat4 invh = inverse_transform(hm);
  const Mat3 r = hm.topLeftCorner<3, 3>();
  const Vec3 c = in.pose.position;
  const Vec3& vb = in.rates.trans;
  const Vec3& w = in.rates.rot;
  o.ticks = ticks_ + 1;
  o.body_accel = ticks_ > 0 ? Vec3((in.rates.trans - prev_rates_.trans) / dt) : Vec3::Zero();
  o.body_ang_accel = ticks_ > 0 ? Vec3((in.rates.rot - prev_rates_.rot) / dt) : Vec3::Zero();
  o.support_mask = 0;
  const double lp = std::exp(-dt / config_.filter_tau);
  q_.base_position = c;
  q_.base_rotation = r;
  v_.segment<3>(0) = vb, v_.segment<3>(3) = w;
  a_.segment<3>(0) = o.body_accel, a_.segment<3>(3) = o.body_ang_accel;
  for (int i = 0; i < kNumLegs; ++i) {
    const int leg = i + 1;
    LegDynamics& l = o.legs[i];
    if (in.support[i]) o.support_mask |= 1 << i;
    const Vec3 pb = transform_point(invh, in.foot_earth[i]);
    l.q = inverse_kinematics(leg, pb);
    const Vec3 qv(l.q.d1, l.q.d2, l.q.theta);
    // analytic: a supporting foot is fixed on the ground; one in the air moves at its sub-phase's constant speed
    const Vec3 pe_dot = (in.support[i] || ticks_ == 0) ? Vec3::Zero() : Vec3((in.foot_earth[i] - prev_foot_[i]) / dt);
    const Vec3 rel_vel = r.transpose() * pe_dot;
    const Vec3 pb_dot = rel_vel - vb - w.cross(pb);
    l.qd = foot_jacobian(leg, l.q).inverse() * pb_dot;
    const Vec3 pb_dd = -w.cross(rel_vel) - o.body_accel - o.body_ang_accel.cross(pb) - w.cross(pb_dot);
    l.qdd_analytic = joint_accelerations(leg, l.q, l.qd, pb_dd);
    // raw: second backward differences; filtered: the raw rates low-passed, the filter's derivative over the tick
    l.qdd_raw = ticks_ >= 2 ? Vec3((qv - 2.0 * q1_[i] + q2_[i]) / (dt * dt)) : Vec3::Zero();
    if (ticks_ == 0) {
      lowpass_[i] = l.qd;
      l.qdd_filtered = Vec3::Zero();
    } else {
      const Vec3 qd_raw = (qv - q1_[i]) / dt;
      const Vec3 y = qd_raw + (lowpass_[i] - qd_raw) * lp;
      l.qdd_filtered = (y - lowpass_[i]) / dt;
      lowpass_[i] = y;
    }
    const Vec3& qdd = config_.forces_from == AccelSource::Raw        ? l.qdd_raw
                      : config_.forces_from == AccelSource::Filtered ? l.qdd_filtered
                                                                     : l.qdd_analytic;
    // the tree's joints of this leg: theta, v = 4 d1, u = 5 d2
    const int j = dof_[i];
    q_.joints[j] = l.q.theta, q_.joints[j + 1] = 4.0 * l.q.d1, q_.joints[j + 2] = 5.0 * l.q.d2;
    v_[6 + j] = l.qd.z(), v_[6 + j + 1] = 4.0 * l.qd.x(), v_[6 + j + 2] = 5.0 * l.qd.y();
    a_[6 + j] = qdd.z(), a_[6 + j + 1] = 4.0 * qdd.x(), a_[6 + j + 2] = 5.0 * qdd.y();
    q2_[i] = q1_[i], q1_[i] = qv;
    prev_foot_[i] = in.foot_earth[i];
  }
  prev_rates_ = in.rates;
  // the base row of the inverse dynamics: the wrench the ground must give (base frame, about the body centre)
  const Eigen::VectorXd& tau = tree_.inverse_dynamics(q_, v_, a_, Vec3(0.0, 0.0, -config_.gravity));
  o.ground_force = r * tau.segment<3>(0);
  o.ground_moment = r * tau.segment<3>(3) + c.cross(o.ground_force);
  o.ground = distribute_ground_forces(in.foot_earth, in.support, o.ground_force, o.ground_moment, config_.ground_z);
  // the model's centre of mass (the links were placed by the inverse dynamics)
  Vec3 com = Vec3::Zero();
  for (int k = 0; k < tree_.link_count(); ++k)
    com += tree_.link(k).mass * (tree_.link_origin(k) + tree_.link_rotation(k) * tree_.link(k).com);
  com /= tree_.total_mass();
  o.cg = com.head<2>();
  // actuator loads: the joints' inverse dynamics (in actuator units: F_d1 = 4 tau_v, F_d2 = 5 tau_u) less the
  // ground's force on the foot through the pantograph (virtual work, tau = -J^T f); power F q'
  o.power_signed = o.power_positive = o.power_absolute = 0.0;
  for (int i = 0; i < kNumLegs; ++i) {
    LegDynamics& l = o.legs[i];
    const int j = dof_[i];
    const Vec3 id(4.0 * tau[6 + j + 1], 5.0 * tau[6 + j + 2], tau[6 + j]);
    const Vec3 f_body = r.transpose() * o.ground.force[i];
    l.actuator = id - foot_jacobian(i + 1, l.q).transpose() * f_body;
    l.power = l.actuator.cwiseProduct(l.qd);
    for (int k = 0; k < 3; ++k) {
      o.power_signed += l.power[k];
      o.power_positive += std::max(0.0, l.power[k]);
      o.power_absolute += std::abs(l.power[k]);
    }
  }
  ++ticks_;
  return o;
}

}  // namespace asv
