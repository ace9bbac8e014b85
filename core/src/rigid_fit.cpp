// The kinematic plant's rigid-fit pose (docs/vehicle.md "The rigid-fit pose").
#include "asv/rigid_fit.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "asv/body_motion.hpp"

namespace asv {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double wrap_angle(double a) {
  a = std::remainder(a, 2.0 * M_PI);  // (-pi, pi]
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}
}  // namespace

Pose pose_from_transform(const Mat4& h) {
  // eq. 3.20: h(2,0) = -sin(pitch), h(2,1) = cos(pitch) sin(roll), h(2,2) = cos(pitch) cos(roll),
  // h(0,0) = cos(yaw) cos(pitch), h(1,0) = sin(yaw) cos(pitch)
  Pose p;
  p.position = h.block<3, 1>(0, 3);
  p.pitch = std::atan2(-h(2, 0), std::hypot(h(0, 0), h(1, 0)));
  p.roll = std::atan2(h(2, 1), h(2, 2));
  p.yaw = std::atan2(h(1, 0), h(0, 0));
  return p;
}

RigidFit fit_rigid_pose(const PerLeg<bool>& use, const PerLeg<Vec3>& body, const PerLeg<Vec3>& ground,
                        double min_spread) {
  RigidFit out;
  out.strain.fill(kNaN);
  for (bool u : use) out.feet += u;
  if (out.feet < 3) return out;
  using Points = Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumLegs>;  // at most six: no heap
  Points src(3, out.feet), dst(3, out.feet);
  for (int i = 0, k = 0; i < kNumLegs; ++i)
    if (use[i]) src.col(k) = body[i], dst.col(k++) = ground[i];
  // collinear feet leave the roll about their line free: the second principal spread of the ground
  // points (the middle eigenvalue of their covariance; the points lie near a plane, so the smallest is ~0)
  const Eigen::Vector3d mean = dst.rowwise().mean();
  const Points centred = dst.colwise() - mean;
  const Mat3 cov = centred * centred.transpose() / static_cast<double>(out.feet);
  Eigen::SelfAdjointEigenSolver<Mat3> eig;
  eig.computeDirect(cov, Eigen::EigenvaluesOnly);
  if (std::sqrt(std::max(eig.eigenvalues()(1), 0.0)) < min_spread) return out;
  const Mat4 h = Eigen::umeyama(src, dst, false);
  out.fitted = true;
  out.pose = pose_from_transform(h);
  out.rotation = h.topLeftCorner<3, 3>();
  for (int i = 0; i < kNumLegs; ++i) {
    if (!use[i]) continue;
    out.strain[i] = (transform_point(h, body[i]) - ground[i]).norm();
    out.max_strain = std::max(out.max_strain, out.strain[i]);
  }
  return out;
}

RigidFitPose::RigidFitPose(RigidFitConfig config) : config_(config) { reset(); }

void RigidFitPose::reset() {
  used_.fill(false);
  ground_.fill(Vec3::Constant(kNaN));
  pose_ = Pose{};
  rotation_ = homogeneous_transform(pose_).topLeftCorner<3, 3>();
}

RigidFitSnapshot RigidFitPose::step(const PerLeg<Vec3>& foot_body, const PerLeg<bool>& contact,
                                    const PerLeg<Vec3>& foot_earth, const PerLeg<std::optional<SubPhase>>& sub_phase,
                                    const Pose& supervisor) {
  RigidFitSnapshot s;
  for (int i = 0; i < kNumLegs; ++i) {
    const bool use = contact[i] && sub_phase[i] == SubPhase::Support;
    if (use && !used_[i]) {  // the foot's first used tick: its ground point, projected onto the ground
      ground_[i] = foot_earth[i];
      ground_[i].z() = ground_under(config_.terrain, config_.ground_z, foot_earth[i].x(), foot_earth[i].y());
    }
    if (!use) ground_[i] = Vec3::Constant(kNaN);
    used_[i] = use;
  }
  const RigidFit fit = fit_rigid_pose(used_, foot_body, ground_, config_.min_spread);
  if (fit.fitted) pose_ = fit.pose, rotation_ = fit.rotation;
  s.fitted = fit.fitted;
  s.feet = fit.feet;
  s.used = used_;
  s.touchdown = ground_;
  s.pose = pose_;
  s.strain = fit.strain;
  s.max_strain = fit.max_strain;
  s.position_error = pose_.position - supervisor.position;
  s.euler_error = Vec3(wrap_angle(pose_.roll - supervisor.roll), wrap_angle(pose_.pitch - supervisor.pitch),
                       wrap_angle(pose_.yaw - supervisor.yaw));
  const Mat3 r_sup = homogeneous_transform(supervisor).topLeftCorner<3, 3>();
  s.rotation_error = Eigen::AngleAxisd(r_sup.transpose() * rotation_).angle();
  return s;
}

}  // namespace asv
