// decelerate.c; per-tick factors scale as factor^(dt/0.01) (docs/ocr_readings.md #9: behaviour does not depend on dt).
#include "asv/deceleration.hpp"

#include <cmath>

namespace asv {

const std::array<double, 6>& decel_factors(DecelFactors which) {
  return which == DecelFactors::Text ? thesis::kDecelText : thesis::kDecelListing;
}

Deceleration decelerate(const BodyRates& rates, double period, double min_period, const std::array<double, 6>& f,
                        double dt) {
  Deceleration d{false, period, rates};
  if (period < min_period) {
    d.slowed = true;
    d.period = min_period;
    const double e = dt / thesis::kDeltaTime;
    for (int k = 0; k < 3; ++k) {
      d.rates.trans[k] *= std::pow(f[k], e);
      d.rates.rot[k] *= std::pow(f[3 + k], e);
    }
  }
  return d;
}

}  // namespace asv
