// body_rates.c and eqs. 3.14-3.39; sign readings from docs/conventions.md ("Body rates").
#include "asv/body_motion.hpp"

#include <algorithm>
#include <cmath>

namespace asv {

Mat4 homogeneous_transform(const Pose& p) {
  // eq. 3.20 (Psi = yaw/azimuth, Phi = pitch/elevation, Theta = roll)
  const double cy = std::cos(p.yaw), sy = std::sin(p.yaw);
  const double cp = std::cos(p.pitch), sp = std::sin(p.pitch);
  const double cr = std::cos(p.roll), sr = std::sin(p.roll);
  Mat4 h;
  h << cy * cp, cy * sp * sr - sy * cr, sy * sr + cy * sp * cr, p.position.x(), sy * cp, cy * cr + sy * sp * sr,
      sy * sp * cr - cy * sr, p.position.y(), -sp, cp * sr, cp * cr, p.position.z(), 0.0, 0.0, 0.0, 1.0;
  return h;
}

Mat4 inverse_transform(const Mat4& h) {
  Mat4 inv = Mat4::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) inv(i, j) = h(j, i);
    // invh[i][3] = -sum_j h[j][i] * h[j][3]   (docs/conventions.md: the line lost at L1399)
    inv(i, 3) = -(h(0, i) * h(0, 3) + h(1, i) * h(1, 3) + h(2, i) * h(2, 3));
  }
  return inv;
}

Vec3 transform_point(const Mat4& m, const Vec3& p) {
  return Vec3(m(0, 0) * p.x() + m(0, 1) * p.y() + m(0, 2) * p.z() + m(0, 3),
              m(1, 0) * p.x() + m(1, 1) * p.y() + m(1, 2) * p.z() + m(1, 3),
              m(2, 0) * p.x() + m(2, 1) * p.y() + m(2, 2) * p.z() + m(2, 3));
}

Vec3 euler_rates(double roll, double pitch, const Vec3& w) {
  // eq. 3.38 (Frank and McGhee)
  const double cr = std::cos(roll), sr = std::sin(roll);
  const double tp = std::tan(pitch), cp = std::cos(pitch);
  const double s = sr * w.y() + cr * w.z();
  return Vec3(w.x() + tp * s, cr * w.y() - sr * w.z(), s / cp);
}

BodyMotionStep body_motion_step(const Pose& pose, const BodyRates& current, const OrderedRates& ordered,
                                const SupportPlane& plane, const BodyMotionParams& prm, double dt) {
  BodyMotionStep out;
  const Mat4 h = homogeneous_transform(pose);
  const Eigen::Matrix3d r = h.topLeftCorner<3, 3>();

  // Altitude: distance of the body centre above the estimated support plane.
  const double height = plane.height_of(pose.position);
  // Desired body plane: parallel to the support plane (body_rates.c: eta_d = eta).
  const Vec3 desired_normal_earth = plane.normal().normalized();
  const Vec3 n = r.transpose() * desired_normal_earth;           // desired normal in body coordinates
  const double gamma = std::acos(std::clamp(n.z(), -1.0, 1.0));  // eq. 3.22
  // Rotation axis k = z_B x z_D / |.| = (-b, a, 0) / |.| (eq. 3.21)
  const double len = std::hypot(n.x(), n.y());
  const double kx = len < 1e-5 ? 0.0 : -n.y() / len;
  const double ky = len < 1e-5 ? 0.0 : n.x() / len;
  const double ka = 1.0 / prm.tau1;

  // Regulation (eqs. 3.25-3.28, signs per docs/conventions.md so that gamma and the height error decay)
  out.ordered.trans = Vec3(ordered.vx, ordered.vy, ka * (prm.desired_height - height));
  out.ordered.rot = Vec3(ka * kx * gamma, ka * ky * gamma, ordered.wz);

  // Regulated axes follow their control law directly; the driver's axes pass the
  // first-order filters (eqs. 3.35-3.37: new = dt (ordered - current) / tau + current).
  out.rates.trans.z() = out.ordered.trans.z();
  out.rates.rot.x() = out.ordered.rot.x();
  out.rates.rot.y() = out.ordered.rot.y();
  out.rates.trans.x() = dt * (ordered.vx - current.trans.x()) / prm.tau2 + current.trans.x();
  out.rates.trans.y() = dt * (ordered.vy - current.trans.y()) / prm.tau3 + current.trans.y();
  out.rates.rot.z() = dt * (ordered.wz - current.rot.z()) / prm.tau3 + current.rot.z();

  // Earth translation rate v_E = R v_B, Euler rates (eq. 3.38), Euler integration (eq. 3.39)
  out.earth_velocity = r * out.rates.trans;
  const Vec3 er = euler_rates(pose.roll, pose.pitch, out.rates.rot);
  out.pose = pose;
  out.pose.position += out.earth_velocity * dt;
  out.pose.roll += er.x() * dt;
  out.pose.pitch += er.y() * dt;
  out.pose.yaw += er.z() * dt;
  out.h = homogeneous_transform(out.pose);
  out.invh = inverse_transform(out.h);
  return out;
}

}  // namespace asv
