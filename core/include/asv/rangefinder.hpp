// The cab's scanning laser rangefinder (docs/terrain.md "The rangefinder"). Range 10 m, a field of view of 40 deg
// on each side of the body axis and from 15 to 75 deg below the horizontal (the thesis, ch. II.B, after its
// Ref. 10); mounted above the cab where the listing draws it (conwalk.c's scanner, x 2.75..3.22 m, y +-0.33 m,
// z 0.68..1.01 m in the body frame): the aperture at the centre of its front face. Angular resolution, rate and
// noise are not in the thesis: the assumed values are stated in docs/terrain.md. Pure: rays cast against the true
// terrain from the body pose, the range noise from a NormalStream seeded by (seed, tick).
#pragma once

#include <cstdint>
#include <vector>

#include "asv/terrain.hpp"
#include "asv/types.hpp"

namespace asv {

struct RangefinderConfig {
  Vec3 mount_body = Vec3(3.22, 0.0, 0.98);   // the aperture in the body frame [m]
  double azimuth_half = 0.6981317007977318;  // 40 deg each side of the body's x axis [rad]
  double depression_min = 0.2617993877991494, depression_max = 1.3089969389957472;  // 15..75 deg below [rad]
  double max_range = 10.0;                                                          // [m]
  int azimuth_samples = 81;                                                         // 1 deg apart (assumed)
  int depression_samples = 61;                                                      // 1 deg apart (assumed)
  double range_sigma = 0.02;  // one standard deviation of the range [m] (assumed)
  double period = 0.2;        // a scan every round(period / dt) ticks [s] (assumed: 5 Hz)
  uint64_t seed = 1;          // the noise's seed
};

// One ray of a scan.
struct RangeReturn {
  double azimuth = 0.0, depression = 0.0;  // in the body frame: left of x positive; below the body's x-y plane [rad]
  Vec3 direction = Vec3::Zero();           // unit, earth frame
  bool hit = false;                        // ground within max_range
  double true_range = 0.0, range = 0.0;    // [m]: the exact hit, and measured (with noise; >= 0)
  Vec3 point = Vec3::Zero();               // the measured point: origin + range * direction, earth frame [m]
};

struct RangeScan {
  int64_t tick = 0;
  Vec3 origin = Vec3::Zero();  // the aperture, earth frame [m]
  std::vector<RangeReturn> rays;
  int hits = 0;
};

class Rangefinder {
 public:
  explicit Rangefinder(RangefinderConfig config = {});
  const RangefinderConfig& config() const { return config_; }
  // Ticks between scans for a run with tick dt (>= 1).
  int64_t every(double dt) const;
  // The scan at `body` (the pose of tick `tick`) against the true terrain. Rays row by row (depression from 15 deg
  // down), each row left to right; noise: NormalStream(splitmix64(seed) ^ tick), one deviate per ray in that order.
  RangeScan scan(const Pose& body, const Terrain& truth, int64_t tick) const;

 private:
  RangefinderConfig config_;
};

}  // namespace asv
