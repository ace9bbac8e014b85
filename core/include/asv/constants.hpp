// Thesis constants (walk.h, walk.c, init.c, driver.c), converted to SI once, here.
// Every other file takes lengths in metres, times in seconds, angles in radians.
// docs/conventions.md ("Constants") fixes the readings of the OCR where the listing is garbled.
#pragma once

#include <array>

namespace asv {

constexpr int kNumLegs = 6;  // legs 1..6; arrays are indexed leg-1

namespace thesis {

constexpr double kCm = 0.01;  // the listing works in cm

// walk.h: gait and timing
constexpr double kBeta = 0.5;              // duty factor BETA
constexpr double kDeltaTime = 0.010;       // DELTA_TIME [s]: the listing's tick
constexpr double kTimeConstant1 = 0.1;     // attitude / altitude regulation [s]
constexpr double kTimeConstant2 = 0.25;    // longitudinal rate filter [s]
constexpr double kTimeConstant3 = 0.5;     // lateral and yaw rate filter [s] (listing L2517-L2522)
constexpr double kEndLiftPhase = 0.2;      // END_LIFT_PHASE (fraction of the transfer)
constexpr double kBeginPlacePhase = 0.8;   // BEGIN_PLACE_PHASE
constexpr double kLongTime = 1000000.0;    // LONG_TIME [s]: "never"
constexpr double kStandingPeriod = 5.0e5;  // periods >= this mean "standing" (trace writes inf)

// walk.h: geometry
constexpr double kLength = 310.0 * kCm;         // LENGTH, front to rear hip [m]
constexpr double kHalfLength = 155.0 * kCm;     // HALFLENGTH [m]
constexpr double kFootLiftHeight = 40.0 * kCm;  // FOOTLIFTHEIGHT [m]
constexpr double kH0 = 160.0 * kCm;             // desired body height [m]
constexpr double kOuterLimit = 6.08 * kCm;      // OUTER_LIMIT [m/s] (gait direction choice)
constexpr double kInnerLimit = 1.52 * kCm;      // INNER_LIMIT [m/s]

// walk.h: pantograph link lengths [m]
constexpr double kL1 = 20.0 * kCm;
constexpr double kL2 = 102.0 * kCm;
constexpr double kL3 = 24.0 * kCm;
constexpr double kL4 = 32.0 * kCm;
constexpr double kL6 = 30.0 * kCm;
constexpr double kPantographRatio = 5.0;

// walk.c: hip attachment points in the body frame [m]
constexpr std::array<double, kNumLegs> kHipX = {155.0 * kCm, 155.0 * kCm, 0.0, 0.0, -155.0 * kCm, -155.0 * kCm};
constexpr std::array<double, kNumLegs> kHipY = {50.0 * kCm,  -50.0 * kCm, 50.0 * kCm,
                                                -50.0 * kCm, 50.0 * kCm,  -50.0 * kCm};
constexpr std::array<double, kNumLegs> kHipZ = {23.0 * kCm, 23.0 * kCm, 23.0 * kCm, 23.0 * kCm, 23.0 * kCm, 23.0 * kCm};
// lateral offset l4: +L4 for left legs (1, 3, 5), -L4 for right legs (2, 4, 6)
constexpr std::array<double, kNumLegs> kL4Signed = {kL4, -kL4, kL4, -kL4, kL4, -kL4};

// init.c: constrained working volumes, body frame [m] (docs/conventions.md: L1468 reads -60, L1471 reads -131)
constexpr double kCwvFrontXMin = 95.0 * kCm, kCwvFrontXMax = 215.0 * kCm, kCwvFrontXCenter = 155.0 * kCm;
constexpr double kCwvMiddleXMin = -60.0 * kCm, kCwvMiddleXMax = 60.0 * kCm, kCwvMiddleXCenter = 0.0;
constexpr double kCwvRearXMin = -215.0 * kCm, kCwvRearXMax = -95.0 * kCm, kCwvRearXCenter = -155.0 * kCm;
constexpr double kCwvLeftYMin = 60.0 * kCm, kCwvLeftYMax = 131.0 * kCm, kCwvLeftYCenter = 95.0 * kCm;
constexpr double kCwvZMin = -240.0 * kCm, kCwvZMax = -80.0 * kCm, kCwvZCenter = -160.0 * kCm;
// The full working volume is not in the thesis: the project's rule (docs/conventions.md) grows every face of each
// constrained box by half the smallest gap between neighbouring boxes (front/middle x gap 0.35 m).
constexpr double kFullVolumeGrowth = 0.175;

// ft_traj.c: FTL foothold projection
constexpr double kFtlProjectionFactor = 0.21666;  // proj_dist = 0.21666 * LENGTH (listing)
constexpr double kFtlFootholdLineY = 82.0 * kCm;  // bfh.y = +-82 cm (listing L3181/L3193)
constexpr double kFtlFootholdZ = -160.0 * kCm;    // bfh.z
constexpr double kWaveTouchdownFraction = 0.9;    // wave touchdown: centre + v * t_min * 0.9
constexpr double kTminMargin = 0.1;               // opt_period.c: (tmin - 0.1); outside CWV -> tmin = 0.1

// driver.c: operator ranges
constexpr double kMaxVx = 2.0;            // [m/s] (+-200 cm/s slide bar)
constexpr double kMaxVy = 1.0;            // [m/s]
constexpr double kMaxWz = 1.0;            // [rad/s]
constexpr double kMaxFtlSpeed = 1.0;      // [m/s]
constexpr double kMaxFtlHeading = 0.375;  // [rad]

// decelerate.c: per-tick (0.01 s) factors, listing L2898-L2903: x, y, z, wx, wy, wz
constexpr std::array<double, 6> kDecelListing = {0.95, 0.7, 0.95, 0.95, 0.95, 0.7};
// the prose (IV.D): -10 % longitudinal, -20 % lateral and yaw; regulated axes as the listing
constexpr std::array<double, 6> kDecelText = {0.9, 0.8, 0.95, 0.95, 0.95, 0.8};
constexpr double kDefaultMinPeriod = 0.8;  // not in the listing (docs/conventions.md): a parameter [s]

// thesis ch. II: the ASV "relatively light (2700 kg) for its size (3.0 m height, 5.2 m length)"
constexpr double kVehicleMass = 2700.0;  // [kg], body, cab and legs together
constexpr double kGravity = 9.80665;     // standard gravity [m/s^2]

}  // namespace thesis
}  // namespace asv
