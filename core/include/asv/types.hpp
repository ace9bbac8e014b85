// Plain value types shared by the walking modules. No I/O, no clocks, no globals.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <string>

#include "asv/constants.hpp"

namespace asv {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;

template <typename T>
using PerLeg = std::array<T, kNumLegs>;

// Creep: the tripod creeping gaits of Table 2.1, FTL with a placing offset (docs/creep.md)
enum class Gait : int8_t { Wave = 1, Ftl = 2, Creep = 3 };
// The gait whose driver commands and foot rules a gait uses: creep walks with FTL steering and the
// FTL foothold chain, so its commands and its legs' LEG_COMMAND are FTL's.
constexpr Gait command_gait(Gait g) { return g == Gait::Creep ? Gait::Ftl : g; }

// Foot sub-phase of a leg cycle (walk.h SUPPORTING .. PLACEMENT; ft_traj.c)
enum class SubPhase : int8_t { Support = 0, Liftoff = 1, Transfer = 2, Placement = 3 };

enum class WorkingVolumeMode : int8_t { Constrained = 0, Full = 1 };
enum class DecelFactors : int8_t { Listing = 0, Text = 1 };
// The period law (docs/reproduction.md "The laws"): Listing is opt_period.c; Stability is the
// look-ahead law of stability_period.hpp; Held holds the cycle period at WalkConfig::min_period (a
// constant-period gait: the creep gait's comparison with the tripod gait, docs/creep.md; core only, no
// scenario key).
enum class PeriodLaw : int8_t { Listing = 0, Stability = 1, Held = 2 };
// The FTL steering law: Centroid is steering.c (eq. 3.4, the body turned toward the line from the
// centroid of the middle and rear footholds to the new head); Minmax is minmax_steering.hpp.
enum class SteeringLaw : int8_t { Centroid = 0, Minmax = 1 };
// The centroid of eq. 3.4 (steering.c): of the middle and rear legs' footholds fh (the listing), or of where those
// feet are (not in the listing; docs/dynamics.md "The FTL turn"): the feet's centroid moves with the feet, the
// footholds' jumps when a leg chooses its next one.
enum class SteeringCentroid : int8_t { Footholds = 0, Feet = 1 };
enum class WaveDirection : int8_t { Backward = 0, Forward = 1 };  // opt_period.c FORWARD / BACKWARD

const char* to_string(Gait g);
const char* to_string(SubPhase s);
const char* to_string(WorkingVolumeMode m);
const char* to_string(PeriodLaw l);
const char* to_string(SteeringLaw l);
const char* to_string(SteeringCentroid c);  // "footholds", "feet"

// Body-frame rates: translation [m/s] and rotation [rad/s] (the listing's trans_rate / rot_rate)
struct BodyRates {
  Vec3 trans = Vec3::Zero();
  Vec3 rot = Vec3::Zero();
};

// Body pose in the earth frame: centre position [m] and Euler angles [rad]
struct Pose {
  Vec3 position = Vec3(0.0, 0.0, thesis::kH0);
  double roll = 0.0, pitch = 0.0, yaw = 0.0;
};

// Leg number (1..6) helpers
constexpr bool is_left(int leg) { return leg % 2 == 1; }
constexpr bool is_front(int leg) { return leg <= 2; }
constexpr bool is_rear(int leg) { return leg >= 5; }

}  // namespace asv
