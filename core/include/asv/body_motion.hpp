// Body motion (body_rates.c; thesis III.E.1-3): attitude and altitude regulation (eqs. 3.21-3.28),
// first-order rate filters (eqs. 3.35-3.37), the body-rate to Euler-rate transform (eq. 3.38),
// Euler integration (eq. 3.39) and the homogeneous transform H (eqs. 3.14-3.20) with its inverse.
#pragma once

#include "asv/support_plane.hpp"
#include "asv/types.hpp"

namespace asv {

// H = T_xyz * Rz(yaw) * Ry(pitch) * Rx(roll)   (eq. 3.20; docs/conventions.md: not the listing's swapped names)
Mat4 homogeneous_transform(const Pose& pose);
// Inverse of a rigid transform: R^T and -R^T t (init.c / body_rates.c; the lost line L1399)
Mat4 inverse_transform(const Mat4& h);
// p2 = m * [p1; 1]   (toolbox.c transform_point)
Vec3 transform_point(const Mat4& m, const Vec3& p);

// Euler-angle rates (roll', pitch', yaw') from body rotation rates (eq. 3.38)
Vec3 euler_rates(double roll, double pitch, const Vec3& omega_body);

struct BodyMotionParams {
  double tau1 = thesis::kTimeConstant1;  // attitude and altitude regulation
  double tau2 = thesis::kTimeConstant2;  // longitudinal rate
  double tau3 = thesis::kTimeConstant3;  // lateral rate and yaw rate
  double desired_height = thesis::kH0;
};

// Ordered driver rates: longitudinal vx, lateral vy [m/s], yaw rate wz [rad/s] (body frame)
struct OrderedRates {
  double vx = 0.0, vy = 0.0, wz = 0.0;
};

struct BodyMotionStep {
  BodyRates ordered;    // what the regulators and the driver ordered (vz, wx, wy from regulation)
  BodyRates rates;      // actual body rates after the filters
  Vec3 earth_velocity;  // R * v_body [m/s]
  Pose pose;            // integrated pose
  Mat4 h, invh;         // transform of the new pose and its inverse
};

// One tick of body_rates.c. `current` are last tick's actual rates (after deceleration).
BodyMotionStep body_motion_step(const Pose& pose, const BodyRates& current, const OrderedRates& ordered,
                                const SupportPlane& plane, const BodyMotionParams& params, double dt);

}  // namespace asv
