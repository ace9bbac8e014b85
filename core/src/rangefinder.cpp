#include "asv/rangefinder.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "asv/body_motion.hpp"

namespace asv {

Rangefinder::Rangefinder(RangefinderConfig config) : config_(config) {
  if (config_.azimuth_samples < 1 || config_.depression_samples < 1 || !(config_.max_range > 0.0) ||
      !(config_.range_sigma >= 0.0) || !(config_.period > 0.0))
    throw std::invalid_argument("rangefinder: samples >= 1, max_range > 0, range_sigma >= 0 and period > 0");
}

int64_t Rangefinder::every(double dt) const { return std::max<int64_t>(1, std::llround(config_.period / dt)); }

RangeScan Rangefinder::scan(const Pose& body, const Terrain& truth, int64_t tick) const {
  const RangefinderConfig& c = config_;
  const Mat4 h = homogeneous_transform(body);
  const Mat3 r = h.block<3, 3>(0, 0);
  RangeScan out;
  out.tick = tick;
  out.origin = transform_point(h, c.mount_body);
  out.rays.reserve(static_cast<std::size_t>(c.azimuth_samples) * c.depression_samples);
  NormalStream noise(splitmix64(c.seed) ^ static_cast<uint64_t>(tick));
  auto angle = [](double lo, double hi, int n, int i) {
    return n == 1 ? 0.5 * (lo + hi) : lo + (hi - lo) * i / (n - 1);
  };
  for (int e = 0; e < c.depression_samples; ++e) {
    const double dep = angle(c.depression_min, c.depression_max, c.depression_samples, e);
    for (int a = 0; a < c.azimuth_samples; ++a) {
      RangeReturn ray;
      ray.depression = dep;
      ray.azimuth = angle(c.azimuth_half, -c.azimuth_half, c.azimuth_samples, a);  // left to right
      const Vec3 d_body(std::cos(dep) * std::cos(ray.azimuth), std::cos(dep) * std::sin(ray.azimuth), -std::sin(dep));
      ray.direction = r * d_body;
      const double n = noise.next();  // drawn for every ray, hit or not: the stream does not depend on the ground
      if (const auto hit = truth.cast(out.origin, ray.direction, c.max_range)) {
        ray.hit = true;
        ray.true_range = hit->range;
        ray.range = std::max(0.0, hit->range + c.range_sigma * n);
        ray.point = out.origin + ray.range * ray.direction;
        ++out.hits;
      }
      out.rays.push_back(ray);
    }
  }
  return out;
}

}  // namespace asv
