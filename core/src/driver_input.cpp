#include "asv/driver_input.hpp"

#include <cmath>

#include "asv/number_text.hpp"

namespace asv {

namespace {

// Clamp one field into [lo, hi]; append a clause to reason when it moved.
void clamp_field(double& value, double lo, double hi, const char* name, const char* unit, ClampResult& r) {
  if (!std::isfinite(value)) return;  // precondition violated: leave it for the caller's is_finite check
  double c = value < lo ? lo : (value > hi ? hi : value);
  if (c == value) return;
  if (!r.reason.empty()) r.reason += "; ";
  r.reason += std::string(name) + " " + number_text(value) + " " + unit + " clamped to " + number_text(c) + " (range " +
              number_text(lo) + ".." + number_text(hi) + " " + unit + ")";
  value = c;
  r.clamped = true;
}

}  // namespace

const char* to_string(DriverInput::Kind k) {
  switch (k) {
    case DriverInput::Kind::Motion:
      return "motion";
    case DriverInput::Kind::Stop:
      return "stop";
    case DriverInput::Kind::Reset:
      return "reset";
  }
  return "?";
}

bool is_finite(const DriverInput& in) {
  return std::isfinite(in.vx) && std::isfinite(in.vy) && std::isfinite(in.wz) && std::isfinite(in.speed) &&
         std::isfinite(in.heading);
}

ClampResult clamp_to_driver_ranges(const DriverInput& in) {
  ClampResult r;
  r.input = in;
  if (in.kind != DriverInput::Kind::Motion) return r;
  DriverInput& o = r.input;
  if (command_gait(in.gait) == Gait::Ftl) {  // FTL and creep: steering-point speed and heading
    clamp_field(o.speed, 0.0, thesis::kMaxFtlSpeed, "speed", "m/s", r);
    clamp_field(o.heading, -thesis::kMaxFtlHeading, thesis::kMaxFtlHeading, "heading", "rad", r);
  } else {
    clamp_field(o.vx, -thesis::kMaxVx, thesis::kMaxVx, "vx", "m/s", r);
    clamp_field(o.vy, -thesis::kMaxVy, thesis::kMaxVy, "vy", "m/s", r);
    clamp_field(o.wz, -thesis::kMaxWz, thesis::kMaxWz, "wz", "rad/s", r);
  }
  return r;
}

}  // namespace asv
