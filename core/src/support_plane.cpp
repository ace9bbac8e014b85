// The support plane on a terrain (support.c's role, docs/terrain.md "The controller on terrain"): a least-squares
// plane through the supporting feet.
#include "asv/support_plane.hpp"

#include <cmath>

namespace asv {

std::optional<SupportPlane> fit_support_plane(const std::vector<Vec3>& points) {
  if (points.size() < 3) return std::nullopt;
  const double n = static_cast<double>(points.size());
  double mx = 0.0, my = 0.0, mz = 0.0;
  for (const Vec3& p : points) mx += p.x(), my += p.y(), mz += p.z();
  mx /= n, my /= n, mz /= n;
  double sxx = 0.0, sxy = 0.0, syy = 0.0, sxz = 0.0, syz = 0.0;
  for (const Vec3& p : points) {
    const double dx = p.x() - mx, dy = p.y() - my, dz = p.z() - mz;
    sxx += dx * dx, sxy += dx * dy, syy += dy * dy, sxz += dx * dz, syz += dy * dz;
  }
  const double det = sxx * syy - sxy * sxy;
  const double scale = (sxx + syy) * (sxx + syy);
  if (!(scale > 0.0) || !(det > 1e-9 * scale)) return std::nullopt;
  const double p = (sxz * syy - syz * sxy) / det;  // dz/dx
  const double q = (syz * sxx - sxz * sxy) / det;  // dz/dy
  // z - mz - p (x - mx) - q (y - my) = 0, normalised so that c > 0
  const double len = std::sqrt(p * p + q * q + 1.0);
  SupportPlane plane;
  plane.a = -p / len, plane.b = -q / len, plane.c = 1.0 / len;
  plane.d = (p * mx + q * my - mz) / len;
  return plane;
}

SupportPlane FittedSupportPlane::estimate(const PerLeg<Vec3>& feet, const PerLeg<bool>& supporting) const {
  std::vector<Vec3> pts;
  for (int i = 0; i < kNumLegs; ++i)
    if (supporting[i]) pts.push_back(feet[i]);
  if (auto p = fit_support_plane(pts)) return *p;
  pts.assign(feet.begin(), feet.end());
  if (auto p = fit_support_plane(pts)) return *p;
  double z = 0.0;
  for (const Vec3& f : feet) z += f.z();
  SupportPlane level;
  level.d = -z / kNumLegs;
  return level;
}

}  // namespace asv
