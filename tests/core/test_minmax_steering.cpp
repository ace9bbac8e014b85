// Tests for minmax_steering.{hpp,cpp}: the excursion, the minmax heading against a brute-force scan,
// and the straight walk where it equals the centroid law's.
#include <gtest/gtest.h>

#include <cmath>

#include "asv/body_motion.hpp"
#include "asv/foothold_selection.hpp"
#include "asv/leg_phase.hpp"
#include "asv/minmax_steering.hpp"

namespace asv {
namespace {

const PerLeg<WorkingVolume> kCwv = working_volumes(WorkingVolumeMode::Constrained);

// The six points of a level body at `pose` with every foot at its volume centre plus `offset` (body).
PerLeg<Vec3> centred(const Pose& pose, const PerLeg<Vec3>& offset = {}) {
  const Mat4 h = homogeneous_transform(pose);
  PerLeg<Vec3> p;
  for (int i = 0; i < kNumLegs; ++i) p[i] = transform_point(h, kCwv[i].center() + offset[i]);
  return p;
}

TEST(MinmaxSteering, ExcursionShare) {
  // leg 1: x 0.95..2.15 (centre 1.55, half-width 0.6), y 0.60..1.31 (init.c's centre 0.95, half-width 0.355)
  const WorkingVolume& v = kCwv[0];
  EXPECT_DOUBLE_EQ(excursion_share(v, v.center()), 0.0);
  EXPECT_NEAR(excursion_share(v, Vec3(2.15, 0.95, -1.6)), 1.0, 1e-12);    // on the x_max face
  EXPECT_NEAR(excursion_share(v, Vec3(1.55, 1.1275, -1.6)), 0.5, 1e-12);  // half a half-width toward y_max
  EXPECT_NEAR(excursion_share(v, Vec3(1.70, 1.1275, -1.6)), 0.5, 1e-12);  // the larger of the two (x: 0.25)
}

TEST(MinmaxSteering, StraightAndCentredItIsTheCentroidLaw) {
  // every foot at its volume centre, going straight: the centroid law's heading is already the best
  Pose pose;
  const PerLeg<Vec3> pts = centred(pose);
  PerLeg<bool> counts;
  counts.fill(true);
  const SteeringResult c = steering_conversion(pose, 0.5, 0.0, pts, 0.01);
  const MinmaxSteeringResult m = minmax_steering(pose, 0.5, 0.0, pts, pts, counts, kCwv, 0.01);
  EXPECT_NEAR(m.steering.desired_yaw, c.desired_yaw, 1e-6);
  EXPECT_NEAR(m.steering.ordered.vx, c.ordered.vx, 1e-3);
  EXPECT_NEAR(m.steering.ordered.vy, c.ordered.vy, 1e-3);
  EXPECT_NEAR(m.steering.ordered.wz, c.ordered.wz, 1e-3);
  // the head moved 5 mm ahead, so each foot is 5 mm behind its centre: 0.005 / 0.6 of the x half-width
  EXPECT_NEAR(m.objective, 0.005 / 0.6, 1e-6);
  EXPECT_NEAR(m.max_excursion, 0.005, 1e-6);
}

TEST(MinmaxSteering, HeadingMinimisesTheLargestExcursion) {
  // the left rear foot 0.5 m ahead of its centre (the inner rear foot of a left turn, near x_max), the
  // right front one 0.3 m ahead: the heading that balances them, against a scan of the window
  Pose pose;
  pose.position = Vec3(3.0, -1.0, 1.6);
  pose.yaw = 0.2;
  PerLeg<Vec3> off{};
  off[4] = Vec3(0.5, 0.0, 0.0);
  off[1] = Vec3(0.3, 0.0, 0.0);
  const PerLeg<Vec3> pts = centred(pose, off);
  PerLeg<bool> counts;
  counts.fill(true);
  MinmaxConfig cfg;
  cfg.offset_rate = 100.0;  // the whole window in one tick
  const MinmaxSteeringResult m = minmax_steering(pose, 1.0, 0.2, pts, pts, counts, kCwv, 0.01, 0.0, cfg);
  EXPECT_GE(m.worst_leg, 1);
  // brute force over the window: the body centre HALFLENGTH behind the new head, every heading
  const SteeringResult c = steering_conversion(pose, 1.0, 0.2, pts, 0.01);
  auto objective = [&](double yaw) {
    const double cx = c.desired_head.x() - thesis::kHalfLength * std::cos(yaw);
    const double cy = c.desired_head.y() - thesis::kHalfLength * std::sin(yaw);
    double worst = 0.0;
    for (int i = 0; i < kNumLegs; ++i) {
      const double dx = pts[i].x() - cx, dy = pts[i].y() - cy;
      const Vec3 q(std::cos(yaw) * dx + std::sin(yaw) * dy, -std::sin(yaw) * dx + std::cos(yaw) * dy, 0.0);
      worst = std::max(worst, excursion_share(kCwv[i], q));
    }
    return worst;
  };
  const double yc = pose.yaw + wrap_angle(c.desired_yaw - pose.yaw);
  double best = 1e9;
  for (int k = 0; k <= 20000; ++k)
    best = std::min(best, objective(yc - cfg.yaw_window + k * 2.0 * cfg.yaw_window / 20000));
  EXPECT_NEAR(m.objective, best, 2e-4);
  EXPECT_LT(m.objective, objective(yc) - 0.05);  // better than the centroid law's heading by > 5 % of a half-width
  EXPECT_LE(std::abs(m.offset), cfg.yaw_window + 1e-12);
}

}  // namespace
}  // namespace asv
