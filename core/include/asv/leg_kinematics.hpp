// Pantograph leg kinematics of the ASV, body frame [m], joint angles [rad].
// Follows thesis eqs. 3.40-3.52 (section III.E.4) and the display section of walk.c
// (listing L1070-L1125: legcoord, d1, d2, theta, alpha, knee, foot, gamma).
// Readings used (docs/conventions.md, "Kinematics"):
//  - rear legs (5, 6) are built rotated 180 deg about z: leg x = hx - foot.x (L1082);
//  - a = 5 L3 + 4 d1 = sqrt(ly^2 + lz^2 - L4^2), d1 = -(5 L3 - a)/4 (L1095; eq. 3.46's -z^2 is +z^2);
//  - theta = asin((a ly +- L4 lz)/(a^2 + L4^2)), + left, - right (L1101-L1105);
//  - FK: x = hx +- 5 d2 (- rear), y = hy + a sin th + l4 cos th, z = hz + l4 sin th - a cos th;
//  - alpha (eq. 3.48) by the law of cosines cos = (L1^2 - L6^2 + r^2)/(2 L1 r), r^2 = d2^2 + (L3 + d1)^2,
//    alpha = pi/2 - atan(d2/(L3 + d1)) - acos(cos);
//  - knee in the baseplate (L2 cos alpha, -(L2 sin alpha - d1)), foot (5 d2, -(5 L3 + 4 d1)),
//    gamma = atan(dx/dz) of knee minus foot (L1122, not eq. 3.52).
// See docs/leg_kinematics.md for the derivations, the joint-limit table and the closing depth.
#pragma once

#include <optional>

#include "asv/types.hpp"
#include "asv/working_volume.hpp"

namespace asv {

// Joint variables: d1 (vertical actuator) [m], d2 (horizontal actuator) [m], theta (hip roll) [rad].
struct JointValues {
  double d1 = 0.0, d2 = 0.0, theta = 0.0;
};

// Display linkage (walk.c): thigh angle alpha [rad], shank angle gamma [rad], knee (body frame) [m].
struct Linkage {
  double alpha = 0.0, gamma = 0.0;
  Vec3 knee = Vec3::Zero();
};

// Mechanical joint ranges (inclusive).
struct JointLimits {
  Range d1, d2, theta;
  bool within(const JointValues& q, double tol = 1e-9) const;
};

// A point of the leg's vertical plane ("baseplate" frame of walk.c): u along the d2 direction
// (forward for legs 1-4, backward for the rotated rear legs), v along the leg axis (up) [m].
// The hip joint (the thigh's d1 = 0 pivot) is the origin.
struct BaseplatePoint {
  double u = 0.0, v = 0.0;
};

Vec3 hip_position(int leg);  // (hx, hy, hz), walk.c; throws std::invalid_argument unless 1 <= leg <= 6

// Foot relative to the hip in leg coordinates (walk.c legcoord_x/y/z; rear legs x = hx - foot.x).
Vec3 leg_coordinates(int leg, const Vec3& foot_body);

// True where d1, theta exist: ly^2 + lz^2 >= L4^2 (holds over every working volume, full too).
bool ik_reachable(int leg, const Vec3& foot_body);

// d2 eq. 3.43, d1 eq. 3.46 (form of docs/conventions.md), theta eq. 3.47 (signs of docs/conventions.md). Outside
// ik_reachable the radicand is clamped at 0 (finite values, FK no longer returns the foot); solve_leg flags it.
JointValues inverse_kinematics(int leg, const Vec3& foot_body);

// Eqs. 3.40-3.42 (form of docs/conventions.md). forward_kinematics(leg, inverse_kinematics(leg, p)) == p.
Vec3 forward_kinematics(int leg, const JointValues& q);

// Baseplate -> body frame, the same map FK applies to the foot (rotation theta about the leg's
// x axis, lateral offset l4): x = hx +- u (- rear), y = hy - v sin th + l4 cos th, z = hz + v cos th + l4 sin th.
Vec3 baseplate_to_body(int leg, double theta, const BaseplatePoint& p);

// Baseplate points of the pantograph (walk.c): foot (5 d2, -(5 L3 + 4 d1)), thigh pivot (0, d1),
// d2 actuator end (d2, -L3) (walk.c: translate(d2, 0, -L3)). Foot = pivot + 5 (actuator - pivot).
BaseplatePoint baseplate_foot(const JointValues& q);
BaseplatePoint baseplate_thigh_pivot(const JointValues& q);
BaseplatePoint baseplate_actuator(const JointValues& q);

// Thigh angle (eq. 3.48, law-of-cosines form of docs/conventions.md); nullopt where the linkage cannot close
// (acos argument outside [-1, 1], i.e. r outside [L6 - L1, L6 + L1], or L3 + d1 <= 0).
std::optional<double> thigh_angle(const JointValues& q);

// alpha, knee (body frame), gamma; nullopt where the linkage cannot close. Never NaN.
std::optional<Linkage> linkage(int leg, const JointValues& q);

// Knee in the baseplate frame (L2 cos alpha, -(L2 sin alpha - d1)) (walk.c L1118-L1119).
BaseplatePoint baseplate_knee(const JointValues& q, double alpha);

// Mechanical limits: the exact ranges of d1, d2, theta over the leg's FULL working volume.
const JointLimits& joint_limits(int leg);

// Ranges of d1, d2, theta over an arbitrary box (foot positions, body frame) of leg `leg`.
// Exact: d2 linear in x; d1 monotone in ly^2 + lz^2; theta has d(theta)/d(ly) = cos(theta)/a > 0,
// d(theta)/d(lz) = sin(theta)/a, so its extremes lie at corners of the (ly, lz) rectangle.
JointLimits joint_ranges_over(int leg, const WorkingVolume& box);

// Body z below which the linkage stops closing on the vertical line through the body-frame point
// (x, y) of leg `leg`: where r = L1 + L6 (acos argument = 1), solved in closed form:
// L3 + d1 = sqrt((L1 + L6)^2 - d2^2), a = L3 + 4 (L3 + d1), z = hz - sqrt(a^2 + L4^2 - ly^2).
// Feet at or above it (down to the upper limit r = L6 - L1) close; nullopt if no such depth exists.
std::optional<double> linkage_closing_depth(int leg, double x_body, double y_body);

struct LegSolution {
  JointValues q;
  std::optional<Linkage> link;
  bool outside_cwv = false;      // foot outside `cwv` (a warning, not a joint-limit violation)
  bool beyond_limits = false;    // d1, d2 or theta outside joint_limits(leg)
  bool ik_domain_error = false;  // IK radicand < 0, or the linkage cannot close (link == nullopt)
};

LegSolution solve_leg(int leg, const Vec3& foot_body, const WorkingVolume& cwv);

}  // namespace asv
