#include "asv/ground_contact.hpp"

#include <algorithm>
#include <cstdio>

namespace asv {

ground_contact_t make_ground_contact(const VehicleSnapshot& s, const Terrain& terrain, int64_t tick, double t,
                                     int64_t utime) {
  ground_contact_t m{};
  m.utime = utime;
  m.tick = tick;
  m.t = t;
  m.max_penetration = 0.0;
  for (int i = 0; i < kNumLegs; ++i) {
    m.contact[i] = s.contact[i];
    m.clearance[i] = s.clearance[i];
    m.ground_height[i] = s.ground[i];
    const Vec3 n = terrain.normal(s.foot_earth[i].x(), s.foot_earth[i].y());
    for (int j = 0; j < 3; ++j) m.ground_normal[i][j] = n[j];
    m.max_penetration = std::max(m.max_penetration, -s.clearance[i]);
  }
  return m;
}

GroundContactStats::GroundContactStats(TransportRef transport) : subs_(std::move(transport), counters_) {
  subs_.on<ground_contact_t>("GROUND_CONTACT", [this](const ground_contact_t& m, const std::string&) {
    ++messages_;
    max_penetration_ = std::max(max_penetration_, m.max_penetration);
    for (int i = 0; i < 6; ++i) {
      contact_ += m.contact[i];
      below_ += m.clearance[i] < -1e-3;
      const double z = m.ground_height[i] + m.clearance[i];  // the foot's earth z
      if (z <= 1e-3) max_hang_ = std::max(max_hang_, m.clearance[i]);
    }
  });
}

std::string GroundContactStats::text() const {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "terrain contacts: %lld leg-ticks in contact, %lld more than 1 mm below the ground (deepest %.3g m); "
                "feet at z = 0 up to %.3g m above the ground",
                static_cast<long long>(contact_), static_cast<long long>(below_), max_penetration_, max_hang_);
  return buf;
}

}  // namespace asv
