// Tests for working_volume.{hpp,cpp}: init.c constrained volumes (listing L1432-L1490, Readings of docs/conventions.md
// of L1468 / L1471), the full-volume rule of docs/conventions.md (faces grown by 0.175 m) and con_work_vol.c's warning.
#include <gtest/gtest.h>

#include <stdexcept>

#include "asv/working_volume.hpp"

namespace asv {
namespace {

void expect_range(const Range& r, double mn, double mx, double c) {
  EXPECT_NEAR(r.min, mn, 1e-12);
  EXPECT_NEAR(r.max, mx, 1e-12);
  EXPECT_NEAR(r.center, c, 1e-12);
}

TEST(WorkingVolume, InitCNumbers) {
  // init.c, cm -> m: cwv[1].x = 95 / 215 / 155, y = 60 / 131 / 95, z = -240 / -80 / -160
  const WorkingVolume v1 = constrained_working_volume(1);
  expect_range(v1.x, 0.95, 2.15, 1.55);
  expect_range(v1.y, 0.60, 1.31, 0.95);
  expect_range(v1.z, -2.40, -0.80, -1.60);
  // cwv[2].y = -131 / -60 / -95
  const WorkingVolume v2 = constrained_working_volume(2);
  expect_range(v2.x, 0.95, 2.15, 1.55);
  expect_range(v2.y, -1.31, -0.60, -0.95);
  // cwv[3].x = -60 / 60 / 0
  expect_range(constrained_working_volume(3).x, -0.60, 0.60, 0.0);
  expect_range(constrained_working_volume(3).y, 0.60, 1.31, 0.95);
  // cwv[4]: docs/conventions.md reads L1468 `x.min = 60` as -60 and L1471 `-1:1.0` as -131
  const WorkingVolume v4 = constrained_working_volume(4);
  expect_range(v4.x, -0.60, 0.60, 0.0);
  expect_range(v4.y, -1.31, -0.60, -0.95);
  // cwv[5].x = -215 / -95 / -155, cwv[6].y = -131 / -60 / -95
  expect_range(constrained_working_volume(5).x, -2.15, -0.95, -1.55);
  expect_range(constrained_working_volume(5).y, 0.60, 1.31, 0.95);
  expect_range(constrained_working_volume(6).x, -2.15, -0.95, -1.55);
  expect_range(constrained_working_volume(6).y, -1.31, -0.60, -0.95);
  for (int leg = 1; leg <= 6; ++leg) {
    expect_range(constrained_working_volume(leg).z, -2.40, -0.80, -1.60);
  }
  EXPECT_TRUE(constrained_working_volume(1).center().isApprox(Vec3(1.55, 0.95, -1.60)));
  EXPECT_TRUE(constrained_working_volume(6).center().isApprox(Vec3(-1.55, -0.95, -1.60)));
}

TEST(WorkingVolume, FullIsConstrainedGrownBy175mm) {
  EXPECT_DOUBLE_EQ(thesis::kFullVolumeGrowth, 0.175);
  for (int leg = 1; leg <= 6; ++leg) {
    const WorkingVolume c = constrained_working_volume(leg), f = full_working_volume(leg);
    const Range* cr[3] = {&c.x, &c.y, &c.z};
    const Range* fr[3] = {&f.x, &f.y, &f.z};
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(fr[k]->min, cr[k]->min - 0.175, 1e-12) << "leg " << leg << " axis " << k;
      EXPECT_NEAR(fr[k]->max, cr[k]->max + 0.175, 1e-12) << "leg " << leg << " axis " << k;
      EXPECT_NEAR(fr[k]->center, cr[k]->center, 1e-12);
      EXPECT_NEAR(fr[k]->width(), cr[k]->width() + 0.35, 1e-12);
    }
  }
  // leg 1 full volume by hand: x 0.775 .. 2.325, y 0.425 .. 1.485, z -2.575 .. -0.625
  const WorkingVolume f1 = full_working_volume(1);
  expect_range(f1.x, 0.775, 2.325, 1.55);
  expect_range(f1.y, 0.425, 1.485, 0.95);
  expect_range(f1.z, -2.575, -0.625, -1.60);
}

TEST(WorkingVolume, NeighboursFullVolumesJustTouch) {
  // constrained gap front/middle: 0.95 - 0.60 = 0.35 m = 2 * 0.175
  EXPECT_NEAR(constrained_working_volume(1).x.min - constrained_working_volume(3).x.max, 0.35, 1e-12);
  for (int side = 0; side < 2; ++side) {
    const int front = 1 + side, middle = 3 + side, rear = 5 + side;
    EXPECT_NEAR(full_working_volume(front).x.min, full_working_volume(middle).x.max, 1e-12);
    EXPECT_NEAR(full_working_volume(middle).x.min, full_working_volume(rear).x.max, 1e-12);
    EXPECT_NEAR(full_working_volume(front).x.min, 0.775, 1e-12);
    EXPECT_NEAR(full_working_volume(rear).x.max, -0.775, 1e-12);
  }
  // left and right full volumes stay apart: 0.425 - (-0.425) = 0.85 m
  EXPECT_NEAR(full_working_volume(1).y.min - full_working_volume(2).y.max, 0.85, 1e-12);
}

TEST(WorkingVolume, ModeDispatchAndContains) {
  const PerLeg<WorkingVolume> c = working_volumes(WorkingVolumeMode::Constrained);
  const PerLeg<WorkingVolume> f = working_volumes(WorkingVolumeMode::Full);
  for (int leg = 1; leg <= 6; ++leg) {
    EXPECT_DOUBLE_EQ(c[leg - 1].x.min, constrained_working_volume(leg).x.min);
    EXPECT_DOUBLE_EQ(f[leg - 1].x.min, full_working_volume(leg).x.min);
    EXPECT_DOUBLE_EQ(working_volume(leg, WorkingVolumeMode::Full).z.min, -2.575);
  }
  const WorkingVolume v = constrained_working_volume(1);
  EXPECT_TRUE(v.contains(Vec3(1.55, 0.95, -1.60)));
  EXPECT_TRUE(v.contains(Vec3(v.x.min, v.y.max, v.z.max)));  // faces are inside (con_work_vol.c uses < and >)
  EXPECT_FALSE(v.contains(Vec3(0.9499, 0.95, -1.60)));
  EXPECT_FALSE(v.contains(Vec3(1.55, 1.3101, -1.60)));
  EXPECT_FALSE(v.contains(Vec3(1.55, 0.95, -2.41)));
  EXPECT_TRUE(full_working_volume(1).contains(Vec3(0.80, 0.95, -2.50)));
  EXPECT_THROW(constrained_working_volume(0), std::invalid_argument);
  EXPECT_THROW(full_working_volume(7), std::invalid_argument);
}

TEST(WorkingVolume, OutsideCwvCountsOnlySupportingLegs) {
  const PerLeg<WorkingVolume> cwv = working_volumes(WorkingVolumeMode::Constrained);
  PerLeg<Vec3> feet;
  PerLeg<SubPhase> sub;
  for (int i = 0; i < 6; ++i) {
    feet[i] = cwv[i].center();
    sub[i] = SubPhase::Support;
  }
  EXPECT_FALSE(outside_cwv(feet, sub, cwv));
  // leg 3 lifted 0.5 m above its volume (z = -0.30 > -0.80) while in transfer: no warning
  feet[2] = Vec3(0.0, 0.95, -0.30);
  sub[2] = SubPhase::Transfer;
  EXPECT_FALSE(outside_cwv(feet, sub, cwv));
  sub[2] = SubPhase::Liftoff;
  EXPECT_FALSE(outside_cwv(feet, sub, cwv));
  sub[2] = SubPhase::Placement;
  EXPECT_FALSE(outside_cwv(feet, sub, cwv));
  sub[2] = SubPhase::Support;
  EXPECT_TRUE(outside_cwv(feet, sub, cwv));
  feet[2] = cwv[2].center();
  // each axis, each side, on leg 6: x below -2.15, y above -0.60, z below -2.40
  for (const Vec3& p : {Vec3(-2.16, -0.95, -1.6), Vec3(-0.94, -0.95, -1.6), Vec3(-1.55, -0.59, -1.6),
                        Vec3(-1.55, -1.32, -1.6), Vec3(-1.55, -0.95, -2.41), Vec3(-1.55, -0.95, -0.79)}) {
    feet[5] = p;
    EXPECT_TRUE(outside_cwv(feet, sub, cwv)) << p.transpose();
  }
  // the same foot is inside the full volume: with the full volumes there is no warning
  feet[5] = Vec3(-2.16, -0.95, -1.6);
  EXPECT_FALSE(outside_cwv(feet, sub, working_volumes(WorkingVolumeMode::Full)));
}

}  // namespace
}  // namespace asv
