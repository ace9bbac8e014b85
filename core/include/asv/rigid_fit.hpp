// The kinematic plant's own pose (docs/vehicle.md "The rigid-fit pose"): the rigid body pose that the
// supporting feet and the measured joints imply. Each supporting foot gives a point pair: where the foot
// is in the body frame (forward kinematics of the measured joints, eqs. 3.40-3.42) and where it stands
// on the ground (its touchdown point). The least-squares rigid transform between the two point sets
// (Umeyama's method, Eigen::umeyama, without scaling) is the body pose; each foot's residual is its
// *strain* (how far the rigid legs would have to stretch to keep every foot where it stands). A
// healthy kinematic run has every strain and the difference from the supervisor's pose at rounding;
// a locked leg that the body drags shows up in both. Pure: no LCM, no I/O, no clocks.
#pragma once

#include <memory>
#include <optional>

#include "asv/leg_kinematics.hpp"
#include "asv/terrain.hpp"
#include "asv/types.hpp"

namespace asv {

// The Euler angles of eq. 3.20 (yaw, pitch, roll: H = Rz(yaw) Ry(pitch) Rx(roll) with the position
// in the last column) back from a transform: the inverse of homogeneous_transform for |pitch| < pi/2.
Pose pose_from_transform(const Mat4& h);

// One least-squares rigid fit.
struct RigidFit {
  bool fitted = false;               // at least 3 feet, not on one line (spread >= min_spread)
  int feet = 0;                      // feet used
  Pose pose;                         // the body pose (meaningful only when fitted)
  Mat3 rotation = Mat3::Identity();  // its attitude as a rotation matrix (body to earth)
  PerLeg<double> strain{};           // |H p_i - w_i| of each foot used [m]; NaN for the others
  double max_strain = 0.0;           // largest strain [m]; 0 when not fitted
};

// Fits the body pose H that carries each used foot's body-frame point `body[i]` onto its ground point
// `ground[i]`: min sum_i |H body[i] - ground[i]|^2 over rotations and translations. `min_spread`: the
// smaller spread of the ground points across their best line (the second singular value of the
// centred points, per sqrt(N)) must reach this, otherwise the feet are (nearly) collinear and the
// roll about that line is undetermined: not fitted.
RigidFit fit_rigid_pose(const PerLeg<bool>& use, const PerLeg<Vec3>& body, const PerLeg<Vec3>& ground,
                        double min_spread = 0.05);

struct RigidFitConfig {
  double ground_z = 0.0;  // level ground: touchdown points are projected onto z = ground_z [m]
  // The true terrain (docs/terrain.md): when set, a touchdown point is projected onto terrain->height(x, y) instead
  // of ground_z (the plant's own ground under the foot, as its contact rule uses it).
  std::shared_ptr<const Terrain> terrain;
  double min_spread = 0.05;  // see fit_rigid_pose [m]
};

// The rigid-fit pose of the kinematic plant after one tick.
struct RigidFitSnapshot {
  bool fitted = false;                 // this tick's pose is a fit (false: the last fitted pose, kept)
  int feet = 0;                        // feet used this tick
  PerLeg<bool> used{};                 // feet used: in contact and their leg reports the support sub-phase
  PerLeg<Vec3> touchdown{};            // each used foot's ground point [m]; NaN for the others
  Pose pose;                           // the fit pose (or the last one)
  PerLeg<double> strain{};             // see RigidFit [m]; NaN for feet not used
  double max_strain = 0.0;             // [m]
  Vec3 position_error = Vec3::Zero();  // pose.position - the supervisor's [m]
  Vec3 euler_error = Vec3::Zero();     // roll, pitch, yaw - the supervisor's, wrapped to (-pi, pi] [rad]
  double rotation_error = 0.0;         // angle of the rotation from the supervisor's attitude to the fit's [rad]
};

// The pose that the supporting feet imply, tick after tick. A foot is used while it is in contact and
// its leg reports the support sub-phase; its ground point is fixed at the first such tick (where the
// plant had the foot then, projected onto the ground) and kept until the foot is no longer used.
// With fewer than 3 non-collinear feet the pose keeps its last value and the snapshot says so.
class RigidFitPose {
 public:
  explicit RigidFitPose(RigidFitConfig config = {});

  // Back to the start: no ground points, the pose at the init pose.
  void reset();

  // One tick: where the plant has each foot in the body frame (forward kinematics of the measured
  // joints) and in the earth frame (only read at a foot's first used tick), its contacts, each leg's
  // reported sub-phase (nullopt: unknown, not used), and the supervisor's pose of the tick (only
  // compared with, never used in the fit).
  RigidFitSnapshot step(const PerLeg<Vec3>& foot_body, const PerLeg<bool>& contact, const PerLeg<Vec3>& foot_earth,
                        const PerLeg<std::optional<SubPhase>>& sub_phase, const Pose& supervisor);

  const Pose& pose() const { return pose_; }

 private:
  RigidFitConfig config_;
  PerLeg<bool> used_{};
  PerLeg<Vec3> ground_{};
  Pose pose_;
  Mat3 rotation_ = Mat3::Identity();  // pose_'s attitude
};

}  // namespace asv
