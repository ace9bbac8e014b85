// Tests for rigid_fit.{hpp,cpp}: the pose that the supporting feet and the measured joints imply
// (docs/vehicle.md "The rigid-fit pose"). A known pose comes back from exact joints to rounding and
// from noisy joints to the noise; collinear or too few feet are not fitted (the pose is kept); in a
// real wave walk the fit equals the supervisor's pose; a locked supporting leg that the body drags
// makes the fit deviate and strains that foot most.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "asv/body_motion.hpp"
#include "asv/foot_trajectory.hpp"
#include "asv/rigid_fit.hpp"
#include "asv/vehicle_model.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {
namespace {

Pose make_pose(double x, double y, double z, double roll, double pitch, double yaw) {
  Pose p;
  p.position = Vec3(x, y, z);
  p.roll = roll, p.pitch = pitch, p.yaw = yaw;
  return p;
}

// Ground points near init.c's footholds, on z = 0, and the joints that put the feet there under `pose`.
struct Stance {
  PerLeg<Vec3> ground{};
  PerLeg<JointValues> joints{};
};
Stance stance_under(const Pose& pose) {
  Stance s;
  const Mat4 invh = inverse_transform(homogeneous_transform(pose));
  for (int leg = 1; leg <= kNumLegs; ++leg) {
    Vec3 w = initial_foot_state(leg).foot_earth + pose.position - Pose{}.position;
    w.z() = 0.0;
    s.ground[leg - 1] = w;
    s.joints[leg - 1] = inverse_kinematics(leg, transform_point(invh, w));
  }
  return s;
}

TEST(RigidFit, PoseFromTransformInvertsEq320) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int n = 0; n < 1000; ++n) {
    const Pose p = make_pose(10 * u(rng), 10 * u(rng), 2 + u(rng), 1.5 * u(rng), 1.5 * u(rng), 3.1 * u(rng));
    const Pose q = pose_from_transform(homogeneous_transform(p));
    EXPECT_LT((q.position - p.position).norm(), 1e-12);
    EXPECT_NEAR(q.roll, p.roll, 1e-12);
    EXPECT_NEAR(q.pitch, p.pitch, 1e-12);
    EXPECT_NEAR(q.yaw, p.yaw, 1e-12);
  }
}

TEST(RigidFit, RecoversAKnownPoseFromExactJointsToRounding) {
  const Pose truth = make_pose(3.2, -1.1, 2.05, 0.03, -0.05, 0.7);
  const Stance s = stance_under(truth);
  PerLeg<Vec3> body{};
  for (int i = 0; i < kNumLegs; ++i) body[i] = forward_kinematics(i + 1, s.joints[i]);
  PerLeg<bool> use;
  use.fill(true);
  const RigidFit f = fit_rigid_pose(use, body, s.ground);
  ASSERT_TRUE(f.fitted);
  EXPECT_EQ(f.feet, 6);
  EXPECT_LT((f.pose.position - truth.position).norm(), 1e-9);
  EXPECT_NEAR(f.pose.roll, truth.roll, 1e-10);
  EXPECT_NEAR(f.pose.pitch, truth.pitch, 1e-10);
  EXPECT_NEAR(f.pose.yaw, truth.yaw, 1e-10);
  EXPECT_LT(f.max_strain, 1e-9);
  // one tripod alone (3 feet) determines it as well
  const PerLeg<bool> tripod = {true, false, false, true, true, false};
  const RigidFit t = fit_rigid_pose(tripod, body, s.ground);
  ASSERT_TRUE(t.fitted);
  EXPECT_EQ(t.feet, 3);
  EXPECT_LT((t.pose.position - truth.position).norm(), 1e-9);
  EXPECT_TRUE(std::isnan(t.strain[1]));
}

TEST(RigidFit, RecoversAKnownPoseFromNoisyJointsToTheNoise) {
  const Pose truth = make_pose(-0.4, 0.8, 1.95, -0.02, 0.04, -0.3);
  const Stance s = stance_under(truth);
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  PerLeg<bool> use;
  use.fill(true);
  for (const double sigma : {1e-5, 1e-4, 1e-3}) {  // actuator noise: d1, d2 [m], theta [rad]
    double worst_pos = 0.0, worst_rot = 0.0, foot_noise_sq = 0.0;
    int samples = 0;
    for (int trial = 0; trial < 200; ++trial) {
      PerLeg<Vec3> body{};
      for (int i = 0; i < kNumLegs; ++i) {
        JointValues q = s.joints[i];
        q.d1 += sigma * n(rng), q.d2 += sigma * n(rng), q.theta += sigma * n(rng);
        body[i] = forward_kinematics(i + 1, q);
        foot_noise_sq += (body[i] - forward_kinematics(i + 1, s.joints[i])).squaredNorm();
        ++samples;
      }
      const RigidFit f = fit_rigid_pose(use, body, s.ground);
      ASSERT_TRUE(f.fitted);
      worst_pos = std::max(worst_pos, (f.pose.position - truth.position).norm());
      const Mat3 r = homogeneous_transform(f.pose).topLeftCorner<3, 3>();
      const Mat3 r0 = homogeneous_transform(truth).topLeftCorner<3, 3>();
      worst_rot = std::max(worst_rot, Eigen::AngleAxisd(r0.transpose() * r).angle());
    }
    const double foot_rms = std::sqrt(foot_noise_sq / samples);  // what the noise does to one foot
    // the fit averages six feet: the body's error stays within the feet's own noise; the rotation
    // error within that over the feet's spread (about 2 m)
    EXPECT_LT(worst_pos, 3.0 * foot_rms) << "sigma " << sigma;
    EXPECT_LT(worst_rot, 3.0 * foot_rms / 1.0) << "sigma " << sigma;
    EXPECT_GT(worst_pos, 0.05 * foot_rms) << "sigma " << sigma;  // the noise does reach the fit
    RecordProperty("worst_pos_sigma_" + std::to_string(sigma), ::testing::PrintToString(worst_pos));
  }
}

TEST(RigidFit, TooFewOrCollinearFeetAreNotFittedAndThePoseIsKept) {
  const Pose truth = make_pose(1.0, 0.0, 2.0, 0.0, 0.0, 0.2);
  const Stance s = stance_under(truth);
  PerLeg<Vec3> body{};
  for (int i = 0; i < kNumLegs; ++i) body[i] = forward_kinematics(i + 1, s.joints[i]);
  const PerLeg<bool> two = {true, true, false, false, false, false};
  EXPECT_FALSE(fit_rigid_pose(two, body, s.ground).fitted);
  // three feet of one side (1, 3, 5) stand on one line: the roll about it is free
  const PerLeg<bool> side = {true, false, true, false, true, false};
  EXPECT_FALSE(fit_rigid_pose(side, body, s.ground).fitted);

  RigidFitPose tracker;
  PerLeg<bool> contact;
  PerLeg<Vec3> feet{};
  for (int i = 0; i < kNumLegs; ++i) feet[i] = forward_kinematics(i + 1, s.joints[i]);
  contact.fill(true);
  PerLeg<std::optional<SubPhase>> sub;
  sub.fill(SubPhase::Support);
  PerLeg<Vec3> earth = s.ground;
  const RigidFitSnapshot a = tracker.step(feet, contact, earth, sub, truth);
  ASSERT_TRUE(a.fitted);
  EXPECT_LT(a.position_error.norm(), 1e-9);
  // only legs 1 and 2 in support: the pose keeps its last value, flagged
  for (int i = 2; i < kNumLegs; ++i) sub[i] = SubPhase::Transfer;
  const RigidFitSnapshot b = tracker.step(feet, contact, earth, sub, make_pose(5, 5, 2, 0, 0, 0));
  EXPECT_FALSE(b.fitted);
  EXPECT_EQ(b.feet, 2);
  EXPECT_LT((b.pose.position - a.pose.position).norm(), 1e-15);
  EXPECT_NEAR(b.position_error.x(), a.pose.position.x() - 5.0, 1e-12);
  // a leg whose sub-phase is unknown (no state yet) is not used
  sub.fill(std::nullopt);
  EXPECT_EQ(tracker.step(feet, contact, earth, sub, truth).feet, 0);
}

// The control loop of test_vehicle_model.cpp (supervisor, then every leg, then the reports back).
struct Loop {
  WalkConfig cfg;
  WalkSupervisor sup;
  std::vector<LegController> legs;
  SupervisorTick last;
  PerLeg<LegTickResult> results{};
  explicit Loop(Gait g) : sup(cfg, g) {
    for (int leg = 1; leg <= kNumLegs; ++leg) legs.emplace_back(leg);
  }
  void step(const DriverInput& in) {
    last = sup.step(in);
    for (int leg = 1; leg <= kNumLegs; ++leg) results[leg - 1] = legs[leg - 1].step(leg_tick_command(last, sup, leg));
    for (int leg = 1; leg <= kNumLegs; ++leg) sup.update_leg(leg, results[leg - 1].state, last.tick);
  }
  PerLeg<std::optional<JointValues>> joints() const {
    PerLeg<std::optional<JointValues>> q;
    for (int i = 0; i < kNumLegs; ++i) q[i] = results[i].joints;
    return q;
  }
  PerLeg<std::optional<SubPhase>> subs() const {
    PerLeg<std::optional<SubPhase>> s;
    for (int i = 0; i < kNumLegs; ++i) s[i] = results[i].state.sub;
    return s;
  }
};

DriverInput walk(Gait g) {
  DriverInput d;
  d.gait = g;
  if (g == Gait::Wave) {
    d.vx = 0.5, d.wz = 0.05;  // a gentle turn: yaw too
  } else {
    d.speed = 0.5, d.heading = 0.05;
  }
  return d;
}

TEST(RigidFitPose, EqualsTheSupervisorsPoseInAHealthyWalk) {
  for (const Gait g : {Gait::Wave, Gait::Ftl}) {
    Loop loop(g);
    VehicleModel vm;
    RigidFitPose fit;
    double worst_pos = 0.0, worst_rot = 0.0, worst_strain = 0.0;
    int fitted = 0;
    for (int k = 1; k <= 1000; ++k) {  // 10 s
      loop.step(walk(g));
      const VehicleSnapshot s = vm.step(loop.last.pose, loop.joints(), loop.last.reset);
      const RigidFitSnapshot f = fit.step(s.foot_body, s.contact, s.foot_earth, loop.subs(), loop.last.pose);
      if (!f.fitted) continue;
      ++fitted;
      worst_pos = std::max(worst_pos, f.position_error.norm());
      worst_rot = std::max(worst_rot, f.rotation_error);
      worst_strain = std::max(worst_strain, f.max_strain);
    }
    EXPECT_EQ(fitted, 1000) << to_string(g);  // a tripod at least is always in support
    EXPECT_LT(worst_pos, 1e-6) << to_string(g);
    EXPECT_LT(worst_rot, 1e-6) << to_string(g);
    EXPECT_LT(worst_strain, 1e-6) << to_string(g);
    EXPECT_GT(loop.sup.pose().position.head<2>().norm(), 2.0) << to_string(g);  // it walked
    RecordProperty(std::string("worst_pos_") + to_string(g), ::testing::PrintToString(worst_pos));
  }
}

TEST(RigidFitPose, ALockedSupportingLegDraggedByTheBodyMakesTheFitDeviate) {
  Loop loop(Gait::Wave);
  VehicleModel vm;
  RigidFitPose fit;
  DriverInput d = walk(Gait::Wave);
  d.wz = 0.0;  // straight
  // walk until leg 3 has just entered support, then its controller dies (hydraulic lock)
  int k = 0;
  bool was_support = true;
  PerLeg<std::optional<JointValues>> q;
  for (;;) {
    ASSERT_LT(++k, 1000);
    loop.step(d);
    const bool support = loop.results[2].state.sub == SubPhase::Support;
    const bool entered = k > 200 && support && !was_support;
    was_support = support;
    q = loop.joints();
    const VehicleSnapshot s = vm.step(loop.last.pose, q, loop.last.reset);
    const RigidFitSnapshot f = fit.step(s.foot_body, s.contact, s.foot_earth, loop.subs(), loop.last.pose);
    ASSERT_LT(f.position_error.norm(), 1e-6);
    if (entered) break;
  }
  const Vec3 body_at_kill = loop.last.pose.position;
  PerLeg<std::optional<SubPhase>> subs = loop.subs();
  RigidFitSnapshot f;
  VehicleSnapshot s;
  for (int n = 0; n < 20; ++n) {  // 0.2 s: leg 3 stays in support (the leg's last report), locked
    loop.step(d);
    q = loop.joints();
    q[2].reset();
    PerLeg<std::optional<SubPhase>> now = loop.subs();
    now[2] = subs[2];
    s = vm.step(loop.last.pose, q, loop.last.reset);
    f = fit.step(s.foot_body, s.contact, s.foot_earth, now, loop.last.pose);
    ASSERT_TRUE(f.fitted);
  }
  const double walked = (loop.last.pose.position - body_at_kill).norm();
  ASSERT_GT(walked, 0.05);
  ASSERT_TRUE(f.used[2]);
  // the vehicle's dragged foot slips by what the body walked; the fit pose lags behind the supervisor's
  // (the locked foot holds it back) and the locked foot carries the largest strain
  EXPECT_NEAR(s.slip[2], walked, 0.02 * walked);
  EXPECT_GT(f.position_error.norm(), 0.05 * walked);
  EXPECT_LT(f.position_error.x(), 0.0);  // behind: the body walks +x
  for (int i = 0; i < kNumLegs; ++i) {
    if (i != 2 && f.used[i]) {
      EXPECT_LT(f.strain[i], f.strain[2]) << "leg " << i + 1;
    }
  }
  EXPECT_GT(f.strain[2], 0.3 * walked);
  RecordProperty("walked", ::testing::PrintToString(walked));
  RecordProperty("position_error", ::testing::PrintToString(f.position_error.norm()));
  RecordProperty("strain_leg3", ::testing::PrintToString(f.strain[2]));
}

// On a terrain the touchdown points go onto the true ground under the feet, not onto z = ground_z: feet standing on
// a 10 deg slope give the pose they stand under (docs/terrain.md).
TEST(RigidFitPose, OnASlopeTheTouchdownPointsGoOntoTheTerrain) {
  TerrainSpec spec;
  spec.kind = TerrainSpec::Kind::Slope;
  spec.pitch = 10.0 * 3.14159265358979323846 / 180.0;
  const auto terrain = std::make_shared<const Terrain>(spec);
  const Pose truth = make_pose(2.0, 0.5, 1.6 + 2.0 * std::tan(spec.pitch), 0.0, -spec.pitch, 0.1);
  const Mat4 invh = inverse_transform(homogeneous_transform(truth));
  const Stance level_stance = stance_under(truth);
  PerLeg<Vec3> body{}, earth{};
  for (int i = 0; i < kNumLegs; ++i) {
    const Vec3& g = level_stance.ground[i];
    const Vec3 on_slope(g.x(), g.y(), terrain->height(g.x(), g.y()));
    body[i] = transform_point(invh, on_slope);     // where the legs' joints put the feet (body frame)
    earth[i] = on_slope + Vec3(0.0, 0.0, 0.0008);  // the plant's foot point: in contact within 1 mm above
  }
  PerLeg<bool> contact;
  contact.fill(true);
  PerLeg<std::optional<SubPhase>> sub;
  sub.fill(SubPhase::Support);
  RigidFitConfig on_terrain;
  on_terrain.terrain = terrain;
  RigidFitPose fit(on_terrain);
  const RigidFitSnapshot a = fit.step(body, contact, earth, sub, truth);
  ASSERT_TRUE(a.fitted);
  EXPECT_LT(a.position_error.norm(), 1e-9);
  EXPECT_LT(a.rotation_error, 1e-9);
  EXPECT_LT(a.max_strain, 1e-9);
  // projected onto z = 0 instead (no terrain given), the same feet give a pose far from the one they stand under
  RigidFitPose level;
  const RigidFitSnapshot b = level.step(body, contact, earth, sub, truth);
  ASSERT_TRUE(b.fitted);
  EXPECT_GT(b.position_error.norm(), 0.1);
}

}  // namespace
}  // namespace asv
