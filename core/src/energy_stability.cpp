#include "asv/energy_stability.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "asv/stability.hpp"

namespace asv {

double normalized_energy_stability_margin(const Vec3& cg, const std::vector<Vec3>& feet) {
  if (feet.empty()) return -std::numeric_limits<double>::infinity();
  std::vector<Eigen::Vector2d> xy;
  for (const Vec3& f : feet) xy.emplace_back(f.x(), f.y());
  const std::vector<Eigen::Vector2d> hull = convex_hull(xy);
  if (hull.size() < 3) return 0.0;
  auto foot_at = [&feet](const Eigen::Vector2d& v) {  // the hull's vertex back in 3-D (the first foot there)
    for (const Vec3& f : feet)
      if (f.x() == v.x() && f.y() == v.y()) return f;
    return Vec3(v.x(), v.y(), 0.0);
  };
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Vec3 a = foot_at(hull[i]), b = foot_at(hull[(i + 1) % hull.size()]);
    const Vec3 e = (b - a).normalized();
    const Vec3 q = a + (cg - a).dot(e) * e;
    const double r = (cg - q).norm();
    const double h = q.z() + r * std::sqrt(std::max(0.0, 1.0 - e.z() * e.z())) - cg.z();
    // counter-clockwise hull: the CG's projection is inside this edge when it is on its left
    const double side = (b.x() - a.x()) * (cg.y() - a.y()) - (b.y() - a.y()) * (cg.x() - a.x());
    best = std::min(best, side >= 0.0 ? h : -h);
  }
  return best;
}

}  // namespace asv
