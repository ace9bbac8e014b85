// Support plane estimation (support.c). The thesis assumes level ground at z = 0; rough terrain
// will provide another SupportPlaneModel (e.g. a plane fitted through the supporting feet).
#pragma once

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

}  // namespace asv
