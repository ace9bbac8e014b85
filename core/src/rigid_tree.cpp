// Recursive Newton-Euler (Featherstone 2008, table 5.1) on a floating base; spatial vectors as pairs of 3-vectors
// (angular, linear) in each link's frame. See rigid_tree.hpp for the conventions.
#include "asv/rigid_tree.hpp"

#include <cmath>
#include <stdexcept>

#include "asv/model_table.hpp"

namespace asv {

namespace {
Mat3 axis_rotation(const Vec3& axis, double angle) { return Eigen::AngleAxisd(angle, axis).toRotationMatrix(); }
}  // namespace

RigidTree::RigidTree(std::vector<TreeLink> links) : links_(std::move(links)) {
  if (links_.empty()) throw std::invalid_argument("rigid tree: no links (link 0 is the floating base)");
  qidx_.assign(links_.size(), -1);
  for (std::size_t i = 0; i < links_.size(); ++i) {
    const TreeLink& l = links_[i];
    const std::string who = "rigid tree: link " + std::to_string(i) + " '" + l.name + "'";
    if (i == 0 && l.parent != -1) throw std::invalid_argument(who + ": the base has parent -1");
    if (i > 0 && (l.parent < 0 || l.parent >= static_cast<int>(i)))
      throw std::invalid_argument(who + ": parent " + std::to_string(l.parent) + " must be one of 0.." +
                                  std::to_string(i - 1));
    if (!(l.mass >= 0.0) || !std::isfinite(l.mass))
      throw std::invalid_argument(who + ": mass " + std::to_string(l.mass) + " must be finite and >= 0");
    if (!l.inertia.allFinite() || (l.inertia - l.inertia.transpose()).norm() > 1e-9 * (1.0 + l.inertia.norm()))
      throw std::invalid_argument(who + ": the inertia must be finite and symmetric");
    if (i > 0 && l.joint != TreeJoint::Fixed) {
      if (std::abs(l.axis.norm() - 1.0) > 1e-9) throw std::invalid_argument(who + ": the joint axis is not unit");
      qidx_[i] = nj_++;
    }
    mass_ += l.mass;
  }
  w_.resize(links_.size());
  tau_.resize(6 + nj_);
}

void RigidTree::place(const TreeConfig& q) const {
  for (std::size_t i = 0; i < links_.size(); ++i) {
    const TreeLink& l = links_[i];
    Work& w = w_[i];
    if (i == 0) {
      w.world_rot = q.base_rotation, w.world_pos = q.base_position;
      w.rot = q.base_rotation, w.pos = q.base_position;
      continue;
    }
    w.rot = l.rot, w.pos = l.pos;
    if (l.joint == TreeJoint::Revolute)
      w.rot = l.rot * axis_rotation(l.axis, q.joints[qidx_[i]]);
    else if (l.joint == TreeJoint::Prismatic)
      w.pos = l.pos + l.rot * (l.axis * q.joints[qidx_[i]]);
    const Work& p = w_[static_cast<std::size_t>(l.parent)];
    w.world_rot = p.world_rot * w.rot;
    w.world_pos = p.world_pos + p.world_rot * w.pos;
  }
}

const Eigen::VectorXd& RigidTree::inverse_dynamics(const TreeConfig& q, const Eigen::VectorXd& v,
                                                   const Eigen::VectorXd& a, const Vec3& gravity) const {
  if (q.joints.size() != nj_ || v.size() != nv() || a.size() != nv())
    throw std::invalid_argument("rigid tree: " + std::to_string(nj_) + " joints and " + std::to_string(nv()) +
                                " velocities expected, got " + std::to_string(q.joints.size()) + ", " +
                                std::to_string(v.size()) + ", " + std::to_string(a.size()));
  place(q);
  // forward pass: velocities and accelerations; gravity as an upward acceleration of the base (Featherstone 5.3)
  for (std::size_t i = 0; i < links_.size(); ++i) {
    const TreeLink& l = links_[i];
    Work& w = w_[i];
    if (i == 0) {
      w.v = v.segment<3>(0), w.w = v.segment<3>(3);
      w.av = a.segment<3>(0) - q.base_rotation.transpose() * gravity, w.aw = a.segment<3>(3);
    } else {
      const Work& p = w_[static_cast<std::size_t>(l.parent)];
      const Mat3 rt = w.rot.transpose();
      w.w = rt * p.w;
      w.v = rt * (p.v + p.w.cross(w.pos));
      w.aw = rt * p.aw;
      w.av = rt * (p.av + p.aw.cross(w.pos));
      const int j = qidx_[i];
      if (j >= 0) {
        const double qd = v[6 + j], qdd = a[6 + j];
        // the joint's motion subspace S (axis in the link frame: a revolute or prismatic joint keeps its axis)
        if (l.joint == TreeJoint::Revolute) {
          const Vec3 s = l.axis * qd;
          w.aw += l.axis * qdd + w.w.cross(s);  // a = X a_p + S qdd + v x (S qd)
          w.av += w.v.cross(s);
          w.w += s;
        } else {
          const Vec3 s = l.axis * qd;
          w.av += l.axis * qdd + w.w.cross(s);
          w.v += s;
        }
        // v x (S qd) uses the link's velocity after the joint: (w + s) x s = w x s, the same
      }
    }
    // f = I a + v x* I v, about the link origin: momentum p = m (v + w x c), angular L = I_c w + c x p
    const Vec3 c = l.com;
    const Vec3 pa = l.mass * (w.av + w.aw.cross(c));
    w.f = pa;
    w.n = l.inertia * w.aw + c.cross(pa);
    const Vec3 p_lin = l.mass * (w.v + w.w.cross(c));
    const Vec3 h_ang = l.inertia * w.w + c.cross(p_lin);
    w.n += w.w.cross(h_ang) + w.v.cross(p_lin);
    w.f += w.w.cross(p_lin);
  }
  // backward pass: joint forces, child wrenches into the parents
  for (std::size_t k = links_.size(); k-- > 0;) {
    const TreeLink& l = links_[k];
    Work& w = w_[k];
    if (k == 0) {
      tau_.segment<3>(0) = w.f;
      tau_.segment<3>(3) = w.n;
      break;
    }
    const int j = qidx_[k];
    if (j >= 0) tau_[6 + j] = l.joint == TreeJoint::Revolute ? l.axis.dot(w.n) : l.axis.dot(w.f);
    Work& p = w_[static_cast<std::size_t>(l.parent)];
    const Vec3 f = w.rot * w.f;
    p.f += f;
    p.n += w.rot * w.n + w.pos.cross(f);
  }
  return tau_;
}

Eigen::MatrixXd RigidTree::mass_matrix(const TreeConfig& q) const {
  const int n = nv();
  Eigen::MatrixXd m(n, n);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd e = Eigen::VectorXd::Zero(n);
  for (int j = 0; j < n; ++j) {
    e[j] = 1.0;
    m.col(j) = inverse_dynamics(q, zero, e, Vec3::Zero());
    e[j] = 0.0;
  }
  return 0.5 * (m + m.transpose());
}

Vec3 RigidTree::center_of_mass(const TreeConfig& q) const {
  place(q);
  Vec3 s = Vec3::Zero();
  for (std::size_t i = 0; i < links_.size(); ++i)
    s += links_[i].mass * (w_[i].world_pos + w_[i].world_rot * links_[i].com);
  return mass_ > 0.0 ? Vec3(s / mass_) : Vec3(q.base_position);
}

RigidTree asv_tree() {
  std::vector<TreeLink> links;
  for (const model::LinkRow& r : model::kLinks) {
    TreeLink l;
    l.name = r.link;
    l.parent = r.parent;
    l.joint = r.kind == model::JointKind::kRevolute    ? TreeJoint::Revolute
              : r.kind == model::JointKind::kPrismatic ? TreeJoint::Prismatic
                                                       : TreeJoint::Fixed;
    l.pos = Vec3(r.origin[0], r.origin[1], r.origin[2]);
    l.axis = Vec3(r.axis[0], r.axis[1], r.axis[2]);
    l.mass = r.mass;
    l.com = Vec3(r.com[0], r.com[1], r.com[2]);
    l.inertia = Vec3(r.inertia[0], r.inertia[1], r.inertia[2]).asDiagonal();
    links.push_back(std::move(l));
  }
  return RigidTree(std::move(links));
}

}  // namespace asv
