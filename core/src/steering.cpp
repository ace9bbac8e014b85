// steering.c, eqs. 3.1-3.13. Readings of docs/conventions.md: the head is at centre + HALFLENGTH (cos, sin)(yaw)
// (L2128 prints '-'); the azimuth difference is wrapped to (-pi, pi].
#include "asv/steering.hpp"

#include <cmath>

namespace asv {

double wrap_angle(double a) {
  constexpr double kPi = 3.14159265358979323846;
  a = std::remainder(a, 2.0 * kPi);  // [-pi, pi]
  return a <= -kPi ? a + 2.0 * kPi : a;
}

SteeringResult steering_conversion(const Pose& pose, double speed, double heading, const PerLeg<Vec3>& fh, double dt) {
  using thesis::kHalfLength;
  SteeringResult s;
  const double yaw = pose.yaw;
  s.head = Vec3(pose.position.x() + kHalfLength * std::cos(yaw), pose.position.y() + kHalfLength * std::sin(yaw),
                pose.position.z());
  // eq. 3.1-3.3: desired head one tick ahead along the ordered velocity (earth frame)
  s.desired_head = s.head + dt * speed * Vec3(std::cos(heading + yaw), std::sin(heading + yaw), 0.0);
  // centroid of the middle and rear footholds (legs 3..6)
  s.foothold_centroid = Eigen::Vector2d((fh[2].x() + fh[3].x() + fh[4].x() + fh[5].x()) / 4.0,
                                        (fh[2].y() + fh[3].y() + fh[4].y() + fh[5].y()) / 4.0);
  // eq. 3.4
  s.desired_yaw =
      std::atan2(s.desired_head.y() - s.foothold_centroid.y(), s.desired_head.x() - s.foothold_centroid.x());
  const double dyaw = wrap_angle(s.desired_yaw - yaw);
  // eq. 3.5-3.7: desired body centre HALFLENGTH behind the desired head
  const double dcgx = s.desired_head.x() - kHalfLength * std::cos(s.desired_yaw);
  const double dcgy = s.desired_head.y() - kHalfLength * std::sin(s.desired_yaw);
  // eq. 3.8-3.10: desired earth rates
  const double xdot = (dcgx - pose.position.x()) / dt;
  const double ydot = (dcgy - pose.position.y()) / dt;
  // eq. 3.11-3.13: to body rates
  s.ordered.vx = std::cos(yaw) * xdot + std::sin(yaw) * ydot;
  s.ordered.vy = std::cos(yaw) * ydot - std::sin(yaw) * xdot;
  s.ordered.wz = dyaw / dt;
  return s;
}

}  // namespace asv
