// The controller's dynamics model (docs/dynamics.md "Forces and the ZMP in the controller"), after the second seed's
// method: the rigid multibody equations of the model file's tree (rigid_tree.hpp, masses from model_table.hpp), the
// ground constraints of the feet in support (they change with the walking mode), and the zero moment point.
//
// Per tick, from the commanded motion of that tick (the supervisor's pose and body rates, the feet the legs planned):
//  - accelerations: the body's are the backward differences of its commanded rates (the rate filters of eqs.
//    3.35-3.37 in Euler form: this is their derivative exactly, and the deceleration's factor per tick); the joints'
//    three ways: *analytic* (the feet's earth motion of ft_traj.c differentiated: a supporting foot is fixed, a foot
//    in the air moves at the constant speed of its sub-phase; the body's motion then gives the joint rates and
//    accelerations through the pantograph's Jacobian, eqs. 3.40-3.42 differentiated twice), *raw* (second backward
//    differences of the joints: impulses at every change of sub-phase, which scale with 1/dt) and *filtered* (the
//    raw joint rates through a first-order low-pass of time constant filter_tau, independent of dt; its derivative
//    averaged over the tick);
//  - the ground's wrench that the motion needs (the base row of the inverse dynamics), the ZMP on the ground and its
//    margin to the support polygon (negative outside);
//  - the feet's forces by one rule for every contact count: normal forces that balance the wrench with the least
//    sum of squares among the non-negative ones (three feet: the unique ones), tangential forces that minimise
//    sum |f_t,i|^2 / f_n,i (each foot's share is f_n,i (u + w z x r_i): a pure translation needs the same friction
//    coefficient at every foot, the least possible); a feasibility check says whether non-negative normal forces
//    exist at all; when not, the unconstrained least-norm normal forces are reported (a foot that would have to pull);
//  - the actuator loads of d1, d2, theta (the joints' inverse dynamics less the foot force through the Jacobian, by
//    virtual work) and their mechanical power.
// Pure: no I/O, no clocks. Level ground: the supporting feet stand on the plane z = ground_z.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <limits>

#include "asv/leg_kinematics.hpp"
#include "asv/rigid_tree.hpp"
#include "asv/types.hpp"

namespace asv {

// Six zero vectors (Eigen's vectors are not zeroed by value-initialisation).
inline PerLeg<Vec3> zero_per_leg() {
  PerLeg<Vec3> v;
  for (Vec3& x : v) x.setZero();
  return v;
}

// Which joint accelerations the forces are computed from.
enum class AccelSource : int8_t { Analytic = 0, Filtered = 1, Raw = 2 };

struct DynamicsConfig {
  double filter_tau = 0.1;  // [s] the low-pass of the filtered accelerations
  AccelSource forces_from = AccelSource::Analytic;
  double gravity = thesis::kGravity;  // [m/s^2], along -z of the earth frame
  double ground_z = 0.0;              // [m] the level ground under the supporting feet
};

// One tick of commanded motion: the pose and rates after the tick, each foot in the earth frame, which feet support.
struct DynamicsInput {
  double dt = thesis::kDeltaTime;
  bool reset = false;  // the motion restarts (init.c): no history
  Pose pose;
  BodyRates rates;  // body frame, after deceleration
  PerLeg<Vec3> foot_earth = zero_per_leg();
  PerLeg<bool> support{};  // the foot carries load (in support, and not excluded as faulty)
};

// The ground forces of one support (distribute_ground_forces()).
struct GroundForces {
  PerLeg<Vec3> force = zero_per_leg();  // the ground's force on each foot, earth frame [N]; 0 in the air
  PerLeg<double> friction{};  // required friction coefficient |f_t| / f_n (0 in the air; inf if f_n <= 0 < |f_t|)
  Eigen::Vector2d zmp = Eigen::Vector2d::Constant(std::nan(""));  // on the ground plane [m]; NaN when F_z <= 0
  double zmp_margin = -std::numeric_limits<double>::infinity();   // [m] to the support polygon, negative outside
  bool feasible = false;                                          // non-negative normal forces balance the wrench
  bool spanned = false;  // three or more supporting feet not in a line: some normal forces balance it
  int pulling_mask = 0;  // infeasible but spanned: bit leg-1 of each foot the least-norm distribution makes pull
  double max_friction = 0.0;
};

// Distributes the ground wrench (total force `force`, moment `moment` about the earth origin, earth frame) over the
// supporting feet on the plane z = ground_z by the rule above.
GroundForces distribute_ground_forces(const PerLeg<Vec3>& feet_earth, const PerLeg<bool>& support, const Vec3& force,
                                      const Vec3& moment, double ground_z = 0.0);

struct LegDynamics {
  JointValues q;                     // d1, d2 [m], theta [rad] (inverse kinematics of the planned foot)
  Vec3 qd = Vec3::Zero();            // analytic joint rates (d1', d2', theta')
  Vec3 qdd_analytic = Vec3::Zero();  // joint accelerations, three ways (d1'', d2'', theta'')
  Vec3 qdd_raw = Vec3::Zero();
  Vec3 qdd_filtered = Vec3::Zero();
  Vec3 actuator = Vec3::Zero();  // F_d1, F_d2 [N], tau_theta [N m]: the actuators' push on the leg
  Vec3 power = Vec3::Zero();     // each actuator's mechanical power [W] (+: it works on the leg)
};

struct DynamicsEstimate {
  int64_t ticks = 0;                             // ticks since the last reset (raw accelerations need 3)
  Vec3 body_accel = Vec3::Zero();                // d/dt of the body's translation rates (body frame) [m/s^2]
  Vec3 body_ang_accel = Vec3::Zero();            // d/dt of the body's rotation rates [rad/s^2]
  Vec3 ground_force = Vec3::Zero();              // the ground's total force the motion needs, earth frame [N]
  Vec3 ground_moment = Vec3::Zero();             // its moment about the earth origin [N m]
  Eigen::Vector2d cg = Eigen::Vector2d::Zero();  // the model's centre of mass, projected [m]
  int support_mask = 0;
  GroundForces ground;
  PerLeg<LegDynamics> legs{};
  double power_signed = 0.0, power_positive = 0.0, power_absolute = 0.0;  // sums over the 18 actuators [W]
};

class DynamicsModel {
 public:
  explicit DynamicsModel(DynamicsConfig config = {});
  const DynamicsConfig& config() const { return config_; }
  const DynamicsEstimate& step(const DynamicsInput& in);
  void reset() { ticks_ = 0; }
  const RigidTree& tree() const { return tree_; }

 private:
  DynamicsConfig config_;
  RigidTree tree_;
  int64_t ticks_ = 0;
  BodyRates prev_rates_;
  PerLeg<Vec3> prev_foot_ = zero_per_leg();
  PerLeg<Vec3> q1_ = zero_per_leg(), q2_ = zero_per_leg();  // joints one and two ticks ago
  PerLeg<Vec3> lowpass_ = zero_per_leg();                   // the low-passed raw joint rates
  PerLeg<int> dof_{};  // index of each leg's theta in the tree's joints (then v, u)
  TreeConfig q_;
  Eigen::VectorXd v_, a_;
  DynamicsEstimate out_;
};

// The pantograph's joint accelerations for a foot acceleration in the body frame: J qdd = pdd - Jdot qd (eqs.
// 3.40-3.42 differentiated twice; J = foot_jacobian()).
Vec3 joint_accelerations(int leg, const JointValues& q, const Vec3& qd, const Vec3& foot_accel_body);

}  // namespace asv
