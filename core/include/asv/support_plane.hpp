// Support plane estimation (support.c). The thesis assumes level ground at z = 0 (LevelGround); on a terrain
// (docs/terrain.md "The controller on terrain") FittedSupportPlane fits a plane through the supporting feet.
#pragma once

#include <optional>
#include <vector>

#include "asv/types.hpp"

namespace asv {

// Plane a*x + b*y + c*z + d = 0 in the earth frame, (a, b, c) a unit normal with c > 0.
struct SupportPlane {
  double a = 0.0, b = 0.0, c = 1.0, d = 0.0;
  Vec3 normal() const { return Vec3(a, b, c); }
  // signed distance of an earth point above the plane [m]
  double height_of(const Vec3& p) const { return a * p.x() + b * p.y() + c * p.z() + d; }
};

class SupportPlaneModel {
 public:
  virtual ~SupportPlaneModel() = default;
  // feet in the earth frame and which of them support the body
  virtual SupportPlane estimate(const PerLeg<Vec3>& feet_earth, const PerLeg<bool>& supporting) const = 0;
};

// support.c: "it is assumed the support plane is flat and at sea level (z = 0)"
class LevelGround final : public SupportPlaneModel {
 public:
  SupportPlane estimate(const PerLeg<Vec3>&, const PerLeg<bool>&) const override { return SupportPlane{}; }
};

// The least-squares plane through earth points: z = z0 + p·(x - x0) + q·(y - y0) minimising the squared vertical
// residuals (the ground is a height field z = h(x, y); x0, y0, z0 the points' means), as a unit-normal plane.
// nullopt with fewer than 3 points or when their (x, y) are collinear (det of the 2x2 normal equations below
// 1e-9 of its scale).
std::optional<SupportPlane> fit_support_plane(const std::vector<Vec3>& points);

// support.c's role on a terrain: the plane fitted through the supporting feet (fit_support_plane; with a tripod it
// is the plane through the three feet). With fewer than 3 supporting feet, or collinear ones, the plane through all
// six feet; if that fails too, the level plane through their mean height.
class FittedSupportPlane final : public SupportPlaneModel {
 public:
  SupportPlane estimate(const PerLeg<Vec3>& feet_earth, const PerLeg<bool>& supporting) const override;
};

}  // namespace asv
