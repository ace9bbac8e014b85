// Pantograph leg kinematics: thesis eqs. 3.40-3.52 (section III.E.4) and the display section of
// walk.c (listing L1070-L1125: legcoord, d1, d2, theta, alpha, knee, foot, gamma).
// Readings used (docs/conventions.md, "Kinematics"; where it and the listing disagree, it is followed):
//  - rear legs (5, 6) rotated 180 deg about z: legcoord_x = hx - foot.x (L1082);
//  - d1 = -(5 L3 - sqrt(ly^2 + lz^2 - L4^2))/4 (L1095; eq. 3.46 prints -z^2 where +z^2 is meant,
//    and uses z_f instead of z_f - h_z); a = 5 L3 + 4 d1 (L1097 prints `5.0*L3-4.0*d1`);
//  - theta = asin((a ly + l4 lz)/(a^2 + L4^2)) with l4 = +L4 left, -L4 right (L1101-L1105);
//  - FK x = hx +- 5 d2 (- rear), y = hy + a sin th + l4 cos th, z = hz + l4 sin th - a cos th
//    (eqs. 3.40-3.42 print `- h_y` and drop h_z);
//  - alpha: law of cosines (L1^2 - L6^2 + r^2)/(2 L1 r) (L1114 prints `- temp1`; eq. 3.48 prints
//    sqrt((l3 - d1)^2 + d2^2)); knee (L2 cos a, -(L2 sin a - d1)) and foot (5 d2, -(5 L3 + 4 d1)) in
//    the baseplate (L1118-L1121, the +0.5 display rounding dropped); gamma = atan(dx/dz) of knee
//    minus foot (L1122-L1124, not eq. 3.52).
// Reading beyond docs/conventions.md: the baseplate frame maps to the body frame exactly as FK maps the foot
// (eqs. 3.49-3.51 are that map applied to the knee, with h_z restored in 3.51).
#include "asv/leg_kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace asv {
namespace {

using namespace thesis;

constexpr double kPi = 3.14159265358979323846;
constexpr double kRatio = kPantographRatio;  // 5
// Rounding slack on the law-of-cosines argument at the exact closing boundary (r = L1 + L6).
constexpr double kAcosSlack = 1e-12;

int index_of(int leg) {
  if (leg < 1 || leg > kNumLegs) throw std::invalid_argument("asv: leg number must be 1..6");
  return leg - 1;
}

double l4_signed(int leg) { return kL4Signed[index_of(leg)]; }

// a = 5 L3 + 4 d1 from the joint values.
double leg_extension(const JointValues& q) { return kRatio * kL3 + 4.0 * q.d1; }

Range make_range(double lo, double hi) { return Range{lo, hi, 0.5 * (lo + hi)}; }

}  // namespace

bool JointLimits::within(const JointValues& q, double tol) const {
  auto in = [tol](const Range& r, double v) { return v >= r.min - tol && v <= r.max + tol; };
  return in(d1, q.d1) && in(d2, q.d2) && in(theta, q.theta);
}

Vec3 hip_position(int leg) {
  const int i = index_of(leg);
  return Vec3(kHipX[i], kHipY[i], kHipZ[i]);
}

Vec3 leg_coordinates(int leg, const Vec3& foot_body) {
  const Vec3 h = hip_position(leg);
  const double lx = is_rear(leg) ? h.x() - foot_body.x() : foot_body.x() - h.x();
  return Vec3(lx, foot_body.y() - h.y(), foot_body.z() - h.z());
}

bool ik_reachable(int leg, const Vec3& foot_body) {
  const Vec3 l = leg_coordinates(leg, foot_body);
  return l.y() * l.y() + l.z() * l.z() - kL4 * kL4 >= 0.0;
}

JointValues inverse_kinematics(int leg, const Vec3& foot_body) {
  const Vec3 l = leg_coordinates(leg, foot_body);
  const double l4 = l4_signed(leg);
  JointValues q;
  q.d2 = l.x() / kRatio;  // eq. 3.43
  const double a = std::sqrt(std::max(0.0, l.y() * l.y() + l.z() * l.z() - kL4 * kL4));
  q.d1 = -(kRatio * kL3 - a) / 4.0;                                 // eq. 3.46 (docs/conventions.md)
  const double s = (a * l.y() + l4 * l.z()) / (a * a + kL4 * kL4);  // eq. 3.47 (docs/conventions.md)
  q.theta = std::asin(std::clamp(s, -1.0, 1.0));
  return q;
}

Vec3 forward_kinematics(int leg, const JointValues& q) {
  const Vec3 h = hip_position(leg);
  const double l4 = l4_signed(leg);
  const double a = leg_extension(q);
  const double s = std::sin(q.theta), c = std::cos(q.theta);
  const double x = is_rear(leg) ? h.x() - kRatio * q.d2 : h.x() + kRatio * q.d2;  // eq. 3.40
  return Vec3(x, h.y() + a * s + l4 * c,                                          // eq. 3.41
              h.z() + l4 * s - a * c);                                            // eq. 3.42
}

Vec3 baseplate_to_body(int leg, double theta, const BaseplatePoint& p) {
  const Vec3 h = hip_position(leg);
  const double l4 = l4_signed(leg);
  const double s = std::sin(theta), c = std::cos(theta);
  const double x = is_rear(leg) ? h.x() - p.u : h.x() + p.u;
  return Vec3(x, h.y() - p.v * s + l4 * c, h.z() + p.v * c + l4 * s);
}

BaseplatePoint baseplate_foot(const JointValues& q) { return {kRatio * q.d2, -leg_extension(q)}; }
BaseplatePoint baseplate_thigh_pivot(const JointValues& q) { return {0.0, q.d1}; }
BaseplatePoint baseplate_actuator(const JointValues& q) { return {q.d2, -kL3}; }

BaseplatePoint baseplate_knee(const JointValues& q, double alpha) {
  return {kL2 * std::cos(alpha), -(kL2 * std::sin(alpha) - q.d1)};
}

std::optional<double> thigh_angle(const JointValues& q) {
  const double t = kL3 + q.d1;  // vertical side of the pivot-actuator triangle
  if (!(t > 0.0) || !std::isfinite(q.d2)) return std::nullopt;
  const double r = std::sqrt(q.d2 * q.d2 + t * t);
  const double c = (kL1 * kL1 - kL6 * kL6 + r * r) / (2.0 * kL1 * r);
  if (!(std::abs(c) <= 1.0 + kAcosSlack)) return std::nullopt;                   // linkage cannot close
  return kPi / 2.0 - std::atan(q.d2 / t) - std::acos(std::clamp(c, -1.0, 1.0));  // eq. 3.48 (docs/conventions.md)
}

std::optional<Linkage> linkage(int leg, const JointValues& q) {
  index_of(leg);
  const std::optional<double> alpha = thigh_angle(q);
  if (!alpha || !std::isfinite(q.theta)) return std::nullopt;
  const BaseplatePoint knee = baseplate_knee(q, *alpha);
  const BaseplatePoint foot = baseplate_foot(q);
  const double top = knee.u - foot.u, bottom = knee.v - foot.v;
  // Listing: gamma = atan(top/bottom). The knee is always above the foot where the linkage closes
  // (bottom > 0, checked over the full volumes in the tests), where atan2 is the same number;
  // atan2 keeps a meaningful angle (no division) should that ever fail.
  Linkage out;
  out.alpha = *alpha;
  out.gamma = std::atan2(top, bottom);
  out.knee = baseplate_to_body(leg, q.theta, knee);
  return out;
}

JointLimits joint_ranges_over(int leg, const WorkingVolume& box) {
  const Vec3 lo = leg_coordinates(leg, box.min_corner());
  const Vec3 hi = leg_coordinates(leg, box.max_corner());
  JointLimits lim;
  // d2 is linear in x (the rear legs' leg x decreases with body x: take min/max).
  lim.d2 = make_range(std::min(lo.x(), hi.x()) / kRatio, std::max(lo.x(), hi.x()) / kRatio);
  // d1 increases with rho^2 = ly^2 + lz^2: nearest and farthest points of the (ly, lz) rectangle
  // from the hip axis. The nearest is interior to an edge when the rectangle straddles ly = 0
  // (it does for every leg: the full volumes reach 0.075 m inboard of the hip).
  auto sq_min = [](double a, double b) { return (a <= 0.0 && b >= 0.0) ? 0.0 : std::min(a * a, b * b); };
  auto sq_max = [](double a, double b) { return std::max(a * a, b * b); };
  const double ly0 = std::min(lo.y(), hi.y()), ly1 = std::max(lo.y(), hi.y());
  const double lz0 = std::min(lo.z(), hi.z()), lz1 = std::max(lo.z(), hi.z());
  auto d1_of = [](double rho2) { return -(kRatio * kL3 - std::sqrt(std::max(0.0, rho2 - kL4 * kL4))) / 4.0; };
  lim.d1 = make_range(d1_of(sq_min(ly0, ly1) + sq_min(lz0, lz1)), d1_of(sq_max(ly0, ly1) + sq_max(lz0, lz1)));
  // theta: (ly, lz) = Rx(theta) (l4, -a) gives d(theta) = (cos th dly + sin th dlz)/a, so
  // d(theta)/d(ly) = cos th / a > 0 (cos th > 0 for feet below the hip): no interior extreme, the
  // extremes lie on the ly = const edges, along which theta is monotone (d/dlz = sin th / a and
  // theta cannot change sign there: theta = 0 solves that ODE). Hence: the rectangle's corners.
  double tmin = std::numeric_limits<double>::infinity(), tmax = -tmin;
  for (double y : {box.y.min, box.y.max}) {
    for (double z : {box.z.min, box.z.max}) {
      const double th = inverse_kinematics(leg, Vec3(box.x.center, y, z)).theta;
      tmin = std::min(tmin, th);
      tmax = std::max(tmax, th);
    }
  }
  lim.theta = make_range(tmin, tmax);
  return lim;
}

const JointLimits& joint_limits(int leg) {
  static const PerLeg<JointLimits> table = [] {
    PerLeg<JointLimits> t;
    for (int l = 1; l <= kNumLegs; ++l) t[l - 1] = joint_ranges_over(l, full_working_volume(l));
    return t;
  }();
  return table[index_of(leg)];
}

std::optional<double> linkage_closing_depth(int leg, double x_body, double y_body) {
  const Vec3 l = leg_coordinates(leg, Vec3(x_body, y_body, 0.0));
  const double d2 = l.x() / kRatio;
  const double rmax = kL1 + kL6;
  if (std::abs(d2) >= rmax) return std::nullopt;
  const double t = std::sqrt(rmax * rmax - d2 * d2);  // L3 + d1 at the boundary
  const double a = kL3 + 4.0 * t;                     // 5 L3 + 4 d1
  const double lz2 = a * a + kL4 * kL4 - l.y() * l.y();
  if (!(lz2 > 0.0)) return std::nullopt;
  return hip_position(leg).z() - std::sqrt(lz2);
}

LegSolution solve_leg(int leg, const Vec3& foot_body, const WorkingVolume& cwv) {
  LegSolution s;
  s.q = inverse_kinematics(leg, foot_body);
  s.link = linkage(leg, s.q);
  s.outside_cwv = !cwv.contains(foot_body);
  s.beyond_limits = !joint_limits(leg).within(s.q);
  s.ik_domain_error = !ik_reachable(leg, foot_body) || !s.link.has_value();
  return s;
}

}  // namespace asv
