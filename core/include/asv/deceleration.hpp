// Deceleration (decelerate.c; thesis IV.D): when the optimal period falls below the minimum the
// vehicle is slowed each tick until the period rises again.
#pragma once

#include <array>

#include "asv/types.hpp"

namespace asv {

struct Deceleration {
  bool slowed;      // the "DECELERATION" warning of the listing
  double period;    // period after the check [s]
  BodyRates rates;  // rates after slowing
};

// Factors for x, y, z, wx, wy, wz, defined per 0.01 s tick: applied as factor^(dt / 0.01)
const std::array<double, 6>& decel_factors(DecelFactors which);

// decelerate.c: `period` is the optimal period before the direction's sign (a negative value means
// "already too short") and is compared as the listing does.
Deceleration decelerate(const BodyRates& rates, double period, double min_period, const std::array<double, 6>& factors,
                        double dt);

}  // namespace asv
