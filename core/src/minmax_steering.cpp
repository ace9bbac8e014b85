// The minmax steering law (minmax_steering.hpp; docs/reproduction.md "The laws"). Eqs. 3.1-3.13 as in
// steering.cpp, with the desired yaw of eq. 3.4 replaced by the minmax heading.
#include "asv/minmax_steering.hpp"

#include <algorithm>
#include <cmath>

#include "asv/body_motion.hpp"
#include "asv/foothold_selection.hpp"
#include "asv/leg_phase.hpp"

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
                                     const PerLeg<WorkingVolume>& cwv, double dt, const MinmaxConfig& cfg) {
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
  double best = yc, best_cost = cost(yc, nullptr);
  const double lo0 = yc - cfg.yaw_window, step = 2.0 * cfg.yaw_window / std::max(1, cfg.scan - 1);
  for (int k = 0; k < cfg.scan; ++k) {
    const double y = lo0 + k * step;
    const double c = cost(y, nullptr);
    if (c < best_cost) best_cost = c, best = y;
  }
  // golden-section refinement in the scan cell around the best sample
  double a = std::max(lo0, best - step), b = std::min(lo0 + 2.0 * cfg.yaw_window, best + step);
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

Pose predicted_pose(const Pose& pose, const BodyRates& rates, double tau) {
  const double vx = rates.trans.x(), vy = rates.trans.y(), w = rates.rot.z();
  double dx, dy;  // displacement in the body frame of now
  if (std::abs(w * tau) < 1e-9) {
    dx = vx * tau, dy = vy * tau;
  } else {
    const double s = std::sin(w * tau), c1 = 1.0 - std::cos(w * tau);
    dx = (s * vx - c1 * vy) / w;
    dy = (c1 * vx + s * vy) / w;
  }
  Pose p = pose;
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  p.position.x() += c * dx - s * dy;
  p.position.y() += s * dx + c * dy;
  p.yaw = pose.yaw + w * tau;
  return p;
}

std::array<double, 6> front_foothold_stances(int leg, double phase, const PerLeg<double>& rel, double period,
                                             double beta) {
  const double t = std::abs(period);
  // the leader lands at its phase 1 (= 0); a follower lands at the first of its touchdowns whose
  // transfer began after the leader's next transfer start, when ft_traj.c's oldfh of the leader is
  // the foothold: one cycle later plus the difference of their relative phases
  std::array<double, 6> out{};
  double land = (1.0 - modulus_one(phase)) * t;
  int who = leg;
  for (int k = 0; k < 3; ++k) {
    if (k > 0) {
      double d = modulus_one(rel[who + 1] - rel[who - 1]);
      if (d < 1e-9) d = 1.0;
      land += (1.0 + d) * t;
      who += 2;
    }
    out[2 * k] = land;
    out[2 * k + 1] = land + beta * t;
  }
  return out;
}

FrontFoothold minmax_front_foothold(int leg, const Pose& pose, const BodyRates& rates, double phase,
                                    const PerLeg<double>& rel, double period, const PerLeg<WorkingVolume>& cwv,
                                    const MinmaxConfig& cfg, double beta) {
  FrontFoothold f;
  const Vec3 start = transform_point(homogeneous_transform(pose), ftl_front_foothold_body(leg, rates));
  const std::array<double, 6> tau = front_foothold_stances(leg, phase, rel, period, beta);
  std::array<Pose, 6> at;
  for (int k = 0; k < 6; ++k) at[k] = predicted_pose(pose, rates, tau[k]);
  auto cost = [&](double x, double y) {
    double worst = 0.0;
    for (int k = 0; k < 6; ++k) {
      const int who = leg + 2 * (k / 2);
      const Vec3 q = planar_body(Vec3(x, y, 0.0), at[k].position.x(), at[k].position.y(), at[k].yaw);
      worst = std::max(worst, excursion_share(cwv[who - 1], q));
    }
    return worst;
  };
  double x = start.x(), y = start.y(), best = cost(x, y);
  f.listing_objective = best;
  // compass search (the objective is a maximum of convex functions of the point: convex)
  static const double kDir[8][2] = {
      {1, 0}, {-1, 0}, {0, 1}, {0, -1}, {0.7071, 0.7071}, {-0.7071, 0.7071}, {0.7071, -0.7071}, {-0.7071, -0.7071}};
  for (double h = cfg.foothold_step; h >= cfg.foothold_tolerance;) {
    bool moved = false;
    for (const auto& d : kDir) {
      const double c = cost(x + h * d[0], y + h * d[1]);
      if (c < best - 1e-12) best = c, x += h * d[0], y += h * d[1], moved = true;
    }
    if (!moved) h *= 0.5;
  }
  f.foothold = Vec3(x, y, start.z());
  f.objective = best;
  return f;
}

}  // namespace asv
