// A ZMP-aware deceleration and stability check (docs/dynamics.md "A ZMP-aware deceleration"). decelerate.c scales
// the actual rates by fixed factors every tick; at 1 m/s that is about 5 m/s^2, which moves the zero moment point
// (ZMP) by h a / g, beyond a tripod's margin. Here the body's horizontal acceleration of a tick is limited to what the
// support polygon allows:
//
//   |a| <= g * spare / h,   spare = max(0, m0 - zmp_margin_min),
//
// with m0 the margin of the ZMP without acceleration (the model's centre of mass projected on the ground: the static
// margin) over the feet in support, h the height of the centre of mass above the ground and g gravity. For a point
// mass the ZMP is the centre of mass's projection moved by -h a / g, and the margin is 1-Lipschitz in the point, so
// under the limit the ZMP's margin stays >= zmp_margin_min in every direction of a (an isotropic bound: the nearest
// edge is assumed to lie in the direction the ZMP moves).
//
//  - decel_law "zmp": the limit applies to the ticks in which decelerate.c slows the body (its trigger, the period
//    below min_period, is kept; the factors give the most it may slow in a tick, the limit the least it must);
//  - stability "zmp": every walking tick's motion (rate filters and deceleration alike) is checked by its point-mass
//    ZMP margin; below zmp_margin_min the tick's acceleration is limited as above and the tick is flagged unstable.
//
// Only the horizontal translation is limited; the rotation rates (wz: the factor 0.7) and the regulated axes keep
// their laws (a yaw acceleration about the centre of mass does not move the ZMP). Pure: no I/O, no clocks.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <vector>

#include "asv/types.hpp"

namespace asv {

enum class DecelLaw : int8_t { Factors = 0, Zmp = 1 };
enum class StabilityCheck : int8_t { Static = 0, Zmp = 1 };

constexpr double kDefaultZmpMarginMin = 0.05;  // [m]

struct ZmpLaw {
  DecelLaw decel_law = DecelLaw::Factors;             // "decel_law": "factors" (decelerate.c) or "zmp"
  StabilityCheck stability = StabilityCheck::Static;  // "stability": "static" or "zmp"
  double margin_min = kDefaultZmpMarginMin;           // "zmp_margin_min" [m], >= 0
  double gravity = thesis::kGravity;                  // [m/s^2]
  bool active() const { return decel_law == DecelLaw::Zmp || stability == StabilityCheck::Zmp; }
};

const char* to_string(DecelLaw d);
const char* to_string(StabilityCheck s);

// The height of the model's centre of mass (models/, model_table.hpp) above the body centre, standing on init.c's
// feet (negative: it lies below; the body's z axis carries it within 2 cm, docs/dynamics.md "The model file").
double model_cg_offset_z();

// The ZMP of a point mass at height h above the ground with horizontal acceleration a: cg - h a / g.
Eigen::Vector2d point_mass_zmp(const Eigen::Vector2d& cg, const Eigen::Vector2d& accel, double h, double g);

// One tick's input: the motion the walk cycle has planned for it.
struct ZmpLimitInput {
  double dt = thesis::kDeltaTime;
  Eigen::Vector2d cg = Eigen::Vector2d::Zero();  // the centre of mass projected on the ground after the tick [m]
  double cg_height = 0.0;                        // h: its height above the ground [m], > 0
  std::vector<Eigen::Vector2d> feet;             // the supporting feet (earth x, y) [m]
  Vec3 prev_earth_velocity = Vec3::Zero();       // the body centre's earth velocity of the last tick's rates [m/s]
  Mat3 rotation = Mat3::Identity();              // body -> earth after the tick
  BodyRates rates;                               // the rates after the filters and decelerate.c (body frame)
  bool slowed = false;                           // decelerate.c slowed the body this tick
};

struct ZmpLimitResult {
  BodyRates rates;              // the rates to walk on (the input's, or limited)
  double static_margin = 0.0;   // m0: the margin of the centre of mass's projection [m]
  double spare = 0.0;           // max(0, m0 - zmp_margin_min) [m]
  double accel_limit = 0.0;     // g spare / h [m/s^2]
  double accel = 0.0;           // |a| of the planned rates [m/s^2] (horizontal, earth frame)
  double planned_margin = 0.0;  // the point-mass ZMP's margin of the planned rates [m]
  double margin = 0.0;          // the point-mass ZMP's margin of the rates walked on [m]
  bool limited = false;         // the rates were changed
  bool unstable = false;        // stability "zmp": the planned margin < zmp_margin_min
};

// Applies the law to one tick. Throws std::invalid_argument on dt <= 0, h <= 0 or a negative margin_min.
ZmpLimitResult zmp_limit(const ZmpLaw& law, const ZmpLimitInput& in);

}  // namespace asv
