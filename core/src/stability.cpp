// Static stability margin: the signed distance from the CG's vertical projection to the nearest
// edge of the support polygon (the convex hull of the supporting feet); thesis section II.D states
// the criterion, the listing has no such module. Sign and degenerate cases as in stability.hpp.
#include "asv/stability.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace asv {
namespace {

using V2 = Eigen::Vector2d;

double cross(const V2& o, const V2& a, const V2& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

double segment_distance(const V2& p, const V2& a, const V2& b) {
  const V2 ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 == 0.0) return (p - a).norm();
  const double t = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

}  // namespace

std::vector<V2> convex_hull(std::vector<V2> pts) {
  std::sort(pts.begin(), pts.end(),
            [](const V2& a, const V2& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() < 3) return pts;
  // Collinearity tolerance scaled to the extent of the point set (cross products are areas).
  double extent = 0.0;
  for (const V2& p : pts) extent = std::max(extent, (p - pts.front()).norm());
  const double tol = 1e-12 * extent * extent;
  // Andrew's monotone chain; points on a hull edge (|cross| <= tol) are dropped.
  std::vector<V2> h(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], pts[i]) <= tol) --k;
    h[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross(h[k - 2], h[k - 1], pts[i]) <= tol) --k;
    h[k++] = pts[i];
  }
  h.resize(k - 1);  // the last point repeats the first
  if (h.size() < 3) {
    // All collinear: the hull is the segment between the extreme points.
    return {pts.front(), pts.back()};
  }
  return h;
}

double stability_margin(const V2& cg, const std::vector<V2>& support_feet) {
  if (support_feet.empty()) return -std::numeric_limits<double>::infinity();
  const std::vector<V2> hull = convex_hull(support_feet);
  if (hull.size() == 1) return -(cg - hull[0]).norm();
  if (hull.size() == 2) return -segment_distance(cg, hull[0], hull[1]);
  bool inside = true;
  double dmin = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < hull.size(); ++i) {
    const V2& a = hull[i];
    const V2& b = hull[(i + 1) % hull.size()];
    if (cross(a, b, cg) < 0.0) inside = false;  // hull is counter-clockwise
    dmin = std::min(dmin, segment_distance(cg, a, b));
  }
  return inside ? dmin : -dmin;
}

}  // namespace asv
