// A rigid multibody tree on a floating base: the recursive Newton-Euler inverse dynamics and the joint-space mass
// matrix (Featherstone, "Rigid Body Dynamics Algorithms", 2008, ch. 5-6), for the controller's dynamics model
// (dynamics.hpp, docs/dynamics.md "Forces and the ZMP in the controller"). Pure: no I/O.
//
// Conventions (those of Pinocchio's free flyer, so that the two can be compared number for number):
//  - link 0 is the base on a free joint; links 1.. each hang on a fixed, revolute or prismatic joint from a parent
//    of smaller index;
//  - a joint's frame is its placement (rotation `rot`, translation `pos` in the parent's frame) followed by the
//    joint's motion along or about `axis` (a unit vector of the joint frame);
//  - generalized velocity v = (base linear velocity of the base origin, base angular velocity, both in the base
//    frame; then the joint rates), acceleration a = dv/dt (the same components differentiated);
//  - generalized forces tau = M(q) a + h(q, v) in the same order: the base's entry is the wrench (force, then moment
//    about the base origin, base frame) that the world must apply to the base for the motion.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "asv/types.hpp"

namespace asv {

enum class TreeJoint : int8_t { Fixed = 0, Revolute = 1, Prismatic = 2 };

struct TreeLink {
  std::string name;
  int parent = -1;  // index of the parent link; -1 only for link 0, the floating base
  TreeJoint joint = TreeJoint::Fixed;
  Mat3 rot = Mat3::Identity();  // the joint's placement in the parent frame
  Vec3 pos = Vec3::Zero();
  Vec3 axis = Vec3::UnitX();    // unit, joint frame (revolute, prismatic)
  double mass = 0.0;            // [kg]
  Vec3 com = Vec3::Zero();      // in the link frame [m]
  Mat3 inertia = Mat3::Zero();  // about the com, link frame axes [kg m^2]
};

// The configuration of the tree: base pose (base -> world) and one value per moving joint, in link order.
struct TreeConfig {
  Vec3 base_position = Vec3::Zero();
  Mat3 base_rotation = Mat3::Identity();
  Eigen::VectorXd joints;
};

class RigidTree {
 public:
  // Throws std::invalid_argument naming the link when the tree is not one (a parent that does not come first, a
  // negative mass, an inertia that is not symmetric, an axis that is not a unit vector).
  explicit RigidTree(std::vector<TreeLink> links);

  int link_count() const { return static_cast<int>(links_.size()); }
  int joint_count() const { return nj_; }  // moving joints
  int nv() const { return 6 + nj_; }
  const TreeLink& link(int i) const { return links_[static_cast<std::size_t>(i)]; }
  // Index of link i's joint in the joint vector (-1: fixed or the base); velocity index = 6 + that.
  int joint_index(int i) const { return qidx_[static_cast<std::size_t>(i)]; }
  double total_mass() const { return mass_; }

  // tau = M(q) a + h(q, v) with gravity `gravity` (world frame, e.g. (0, 0, -9.80665)); sizes nv.
  // Not thread-safe (a workspace of the tree is reused).
  const Eigen::VectorXd& inverse_dynamics(const TreeConfig& q, const Eigen::VectorXd& v, const Eigen::VectorXd& a,
                                          const Vec3& gravity) const;
  // M(q), nv x nv (by unit accelerations through inverse_dynamics without velocity and gravity).
  Eigen::MatrixXd mass_matrix(const TreeConfig& q) const;
  // The pose of every link in the world after the last inverse_dynamics() or place() (rotation, origin).
  void place(const TreeConfig& q) const;
  const Mat3& link_rotation(int i) const { return w_[static_cast<std::size_t>(i)].world_rot; }
  const Vec3& link_origin(int i) const { return w_[static_cast<std::size_t>(i)].world_pos; }
  // The centre of mass of the whole tree in the world at q.
  Vec3 center_of_mass(const TreeConfig& q) const;

 private:
  struct Work {
    Mat3 rot;  // parent <- link at q
    Vec3 pos;  // link origin in the parent frame at q
    Mat3 world_rot;
    Vec3 world_pos;
    Vec3 w, v;    // spatial velocity (angular, linear at the origin), link frame
    Vec3 aw, av;  // spatial acceleration
    Vec3 n, f;    // spatial force (moment about the origin, force), link frame
  };
  void forward(const TreeConfig& q) const;
  std::vector<TreeLink> links_;
  std::vector<int> qidx_;
  int nj_ = 0;
  double mass_ = 0.0;
  mutable std::vector<Work> w_;
  mutable Eigen::VectorXd tau_;
};

// The ASV's tree from the model table (model_table.hpp, generated from models/generate.py): link 0 the body (the cab
// fixed to it), per leg the joints theta, v (= 4 d1), u (= 5 d2) and the foot point.
RigidTree asv_tree();

}  // namespace asv
