// Working volumes of the six feet, body frame [m].
// Follows init.c (the constrained working volume table, listing L1432-L1490) and con_work_vol.c
// (the "OUTSIDE CWV" warning, listing L2611-L2670).
// Readings used (docs/conventions.md): init.c L1468 `cwv[4].x.min = 60` is -0.60 m and L1471 `-1:1.0` is -1.31 m
// (both already in constants.hpp); the full working volume is not in the thesis: the project's rule
// (docs/conventions.md) grows every face of the constrained box by kFullVolumeGrowth = 0.175 m (see
// docs/leg_kinematics.md).
#pragma once

#include "asv/types.hpp"

namespace asv {

// One axis of a working volume (init.c `min`, `max`, `center`) [m].
struct Range {
  double min = 0.0, max = 0.0, center = 0.0;
  // Inclusive: con_work_vol.c warns only when a coordinate is strictly < min or > max.
  bool contains(double v) const { return v >= min && v <= max; }
  double width() const { return max - min; }
};

// An axis-aligned box in the body frame (init.c `work_vol`).
struct WorkingVolume {
  Range x, y, z;
  bool contains(const Vec3& p) const { return x.contains(p.x()) && y.contains(p.y()) && z.contains(p.z()); }
  Vec3 center() const { return Vec3(x.center, y.center, z.center); }
  Vec3 min_corner() const { return Vec3(x.min, y.min, z.min); }
  Vec3 max_corner() const { return Vec3(x.max, y.max, z.max); }
};

// The init.c constrained working volume of leg 1..6 (throws std::invalid_argument otherwise).
WorkingVolume constrained_working_volume(int leg);

// The full working volume: the constrained box with every face moved out by
// thesis::kFullVolumeGrowth (rule of docs/conventions.md); same centre. Neighbouring full volumes (front/middle,
// middle/rear) just touch in x.
WorkingVolume full_working_volume(int leg);

WorkingVolume working_volume(int leg, WorkingVolumeMode m);
PerLeg<WorkingVolume> working_volumes(WorkingVolumeMode m);

// con_work_vol.c: true ("OUTSIDE CWV") when some SUPPORTING foot lies outside its volume.
// Feet in lift-off, transfer or placement are not checked.
bool outside_cwv(const PerLeg<Vec3>& foot_body, const PerLeg<SubPhase>& sub, const PerLeg<WorkingVolume>& cwv);

}  // namespace asv
