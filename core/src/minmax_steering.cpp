// The minmax steering law (minmax_steering.hpp; docs/reproduction.md "The laws"). Eqs. 3.1-3.13 as in
// steering.cpp, with the desired yaw of eq. 3.4 replaced by the minmax heading.
#include "asv/minmax_steering.hpp"

#include <algorithm>
#include <cmath>

namespace asv {

double excursion_share(const WorkingVolume& v, const Vec3& q) {
  const double ex = std::abs(q.x() - v.x.center) / (0.5 * v.x.width());
  const double ey = std::abs(q.y() - v.y.center) / (0.5 * v.y.width());
  return std::max(ex, ey);
}

namespace {

// A point of the earth frame in the body frame of a level pose at (cx, cy) with heading yaw (x, y only).
Vec3 planar_body(const Vec3& p, double cx, double cy, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw), dx = p.x() - cx, dy = p.y() - cy;
  return Vec3(c * dx + s * dy, -s * dx + c * dy, p.z());
}

struct Objective {
  double value = 0;  // the largest share
  double metres = 0;
  int leg = 0;
};

Objective excursion_at(const PerLeg<Vec3>& points, const PerLeg<bool>& counts, const PerLeg<WorkingVolume>& cwv,
                       double cx, double cy, double yaw) {
  Objective o;
  for (int i = 0; i < kNumLegs; ++i) {
    if (!counts[i]) continue;
    const Vec3 q = planar_body(points[i], cx, cy, yaw);
    const double e = excursion_share(cwv[i], q);
    if (!o.leg || e > o.value) {
      o.value = e, o.leg = i + 1;
      o.metres = std::hypot(q.x() - cwv[i].x.center, q.y() - cwv[i].y.center);
    }
  }
  return o;
}

}  // namespace

MinmaxSteeringResult minmax_steering(const Pose& pose, double speed, double heading, const PerLeg<Vec3>& fh,
                                     const PerLeg<Vec3>& points, const PerLeg<bool>& counts,
                                     const PerLeg<WorkingVolume>& cwv, double dt, double previous_offset,
                                     const MinmaxConfig& cfg) {
  using thesis::kHalfLength;
  MinmaxSteeringResult r;
  r.steering = steering_conversion(pose, speed, heading, fh, dt);  // the head, and eq. 3.4's yaw
  SteeringResult& s = r.steering;
  r.centroid_yaw = s.desired_yaw;
  const double hx = s.desired_head.x(), hy = s.desired_head.y();
  // the body centre HALFLENGTH behind the new head along the candidate heading (eqs. 3.5-3.7)
  auto cost = [&](double yaw, Objective* out) {
    const Objective o =
        excursion_at(points, counts, cwv, hx - kHalfLength * std::cos(yaw), hy - kHalfLength * std::sin(yaw), yaw);
    if (out) *out = o;
    return o.value + cfg.tie_weight * std::abs(yaw - r.centroid_yaw);
  };
  // the centroid law's yaw, unwrapped next to the present one
  const double yc = pose.yaw + wrap_angle(r.centroid_yaw - pose.yaw);
  r.centroid_yaw = yc;
  // the offset from the centroid law's yaw: within yaw_window, and within offset_rate * dt of the last one
  const double lo_off = std::max(-cfg.yaw_window, std::min(cfg.yaw_window, previous_offset) - cfg.offset_rate * dt);
  const double hi_off = std::min(cfg.yaw_window, std::max(-cfg.yaw_window, previous_offset) + cfg.offset_rate * dt);
  const double lo0 = yc + lo_off, hi0 = yc + std::max(lo_off, hi_off);
  double best = std::min(hi0, std::max(lo0, yc + previous_offset)), best_cost = cost(best, nullptr);
  const double step = (hi0 - lo0) / std::max(1, cfg.scan - 1);
  for (int k = 0; k < cfg.scan; ++k) {
    const double y = lo0 + k * step;
    const double c = cost(y, nullptr);
    if (c < best_cost) best_cost = c, best = y;
  }
  // golden-section refinement in the scan cell around the best sample
  double a = std::max(lo0, best - step), b = std::min(hi0, best + step);
  constexpr double kG = 0.6180339887498949;
  double x1 = b - kG * (b - a), x2 = a + kG * (b - a);
  double f1 = cost(x1, nullptr), f2 = cost(x2, nullptr);
  for (int k = 0; k < cfg.refine; ++k) {
    if (f1 < f2) {
      b = x2, x2 = x1, f2 = f1, x1 = b - kG * (b - a), f1 = cost(x1, nullptr);
    } else {
      a = x1, x1 = x2, f1 = f2, x2 = a + kG * (b - a), f2 = cost(x2, nullptr);
    }
  }
  const double xm = f1 < f2 ? x1 : x2;
  if (std::min(f1, f2) < best_cost) best = xm;
  Objective o;
  cost(best, &o);
  r.objective = o.value;
  r.max_excursion = o.metres;
  r.worst_leg = o.leg;
  r.offset = best - yc;

  // eqs. 3.5-3.13 with the minmax heading
  s.desired_yaw = wrap_angle(best);
  const double dyaw = wrap_angle(best - pose.yaw);
  const double dcgx = hx - kHalfLength * std::cos(best), dcgy = hy - kHalfLength * std::sin(best);
  const double xdot = (dcgx - pose.position.x()) / dt, ydot = (dcgy - pose.position.y()) / dt;
  const double yaw = pose.yaw;
  s.ordered.vx = std::cos(yaw) * xdot + std::sin(yaw) * ydot;
  s.ordered.vy = std::cos(yaw) * ydot - std::sin(yaw) * xdot;
  s.ordered.wz = dyaw / dt;
  return r;
}

}  // namespace asv
