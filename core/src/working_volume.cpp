// Working volumes: init.c (constrained working volume table, listing L1432-L1490) and
// con_work_vol.c (the "OUTSIDE CWV" warning, listing L2611-L2670).
// Readings of docs/conventions.md: L1468 `cwv[4].x.min = 60` is -0.60 m, L1471 `-1:1.0` is -1.31 m (constants.hpp);
// the full working volume is the project's rule (docs/conventions.md) (every face grown by kFullVolumeGrowth = 0.175
// m): the thesis gives no joint ranges from which a volume could be derived (docs/leg_kinematics.md).
#include "asv/working_volume.hpp"

#include <stdexcept>

namespace asv {
namespace {

void check_leg(int leg) {
  if (leg < 1 || leg > kNumLegs) throw std::invalid_argument("asv: leg number must be 1..6");
}

Range grown(const Range& r, double d) { return Range{r.min - d, r.max + d, r.center}; }

}  // namespace

WorkingVolume constrained_working_volume(int leg) {
  using namespace thesis;
  check_leg(leg);
  WorkingVolume v;
  if (is_front(leg)) {
    v.x = Range{kCwvFrontXMin, kCwvFrontXMax, kCwvFrontXCenter};
  } else if (is_rear(leg)) {
    v.x = Range{kCwvRearXMin, kCwvRearXMax, kCwvRearXCenter};
  } else {
    v.x = Range{kCwvMiddleXMin, kCwvMiddleXMax, kCwvMiddleXCenter};
  }
  if (is_left(leg)) {
    v.y = Range{kCwvLeftYMin, kCwvLeftYMax, kCwvLeftYCenter};
  } else {  // right legs: the mirror image (init.c cwv[2].y = -131 / -60 / -95)
    v.y = Range{-kCwvLeftYMax, -kCwvLeftYMin, -kCwvLeftYCenter};
  }
  v.z = Range{kCwvZMin, kCwvZMax, kCwvZCenter};
  return v;
}

WorkingVolume full_working_volume(int leg) {
  const WorkingVolume c = constrained_working_volume(leg);
  const double g = thesis::kFullVolumeGrowth;
  return WorkingVolume{grown(c.x, g), grown(c.y, g), grown(c.z, g)};
}

WorkingVolume working_volume(int leg, WorkingVolumeMode m) {
  return m == WorkingVolumeMode::Full ? full_working_volume(leg) : constrained_working_volume(leg);
}

PerLeg<WorkingVolume> working_volumes(WorkingVolumeMode m) {
  PerLeg<WorkingVolume> out;
  for (int leg = 1; leg <= kNumLegs; ++leg) out[leg - 1] = working_volume(leg, m);
  return out;
}

bool outside_cwv(const PerLeg<Vec3>& foot_body, const PerLeg<SubPhase>& sub, const PerLeg<WorkingVolume>& cwv) {
  for (int i = 0; i < kNumLegs; ++i) {
    if (sub[i] == SubPhase::Support && !cwv[i].contains(foot_body[i])) return true;
  }
  return false;
}

}  // namespace asv
