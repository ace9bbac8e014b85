// ft_traj.c (transfer_trajectory): wave-gait touchdown points and FTL front footholds.
#include "asv/foothold_selection.hpp"

#include <algorithm>
#include <cmath>

namespace asv {

namespace {
double axis_time_from_centre(const Range& r, double v) {
  if (v < 0.0) return (r.min - r.center) / v;
  if (v > 0.0) return (r.max - r.center) / v;
  return thesis::kLongTime;
}
}  // namespace

Vec3 wave_touchdown_body(const WorkingVolume& cwv, const BodyRates& rates) {
  const Vec3 c = cwv.center();
  // velocity of the body point at the volume centre (the foot moves opposite to it in support)
  const Vec3 v = rates.trans + rates.rot.cross(c);
  const double t = std::min(
      {axis_time_from_centre(cwv.x, v.x()), axis_time_from_centre(cwv.y, v.y()), axis_time_from_centre(cwv.z, v.z())});
  return c + v * (t * thesis::kWaveTouchdownFraction);
}

double steering_point_heading(const BodyRates& rates) {
  // docs/conventions.md: leg 2's form for both front legs (leg 1's line L3178 is garbled)
  return std::atan2(rates.trans.y() + rates.rot.z() * thesis::kHalfLength, rates.trans.x());
}

Vec3 ftl_front_foothold_body(int leg, const BodyRates& rates) {
  const double hd = steering_point_heading(rates);
  const double d = thesis::kFtlProjectionFactor * thesis::kLength;
  const double yc = is_left(leg) ? thesis::kFtlFootholdLineY : -thesis::kFtlFootholdLineY;
  const double x = thesis::kHalfLength + d * std::cos(hd) - (yc - d * std::sin(hd)) * std::tan(hd);
  return Vec3(x, yc, thesis::kFtlFootholdZ);
}

}  // namespace asv
