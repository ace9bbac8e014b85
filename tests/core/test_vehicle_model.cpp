// Tests for vehicle_model.{hpp,cpp}: the simulated machine fed by a real run (WalkSupervisor and
// six LegControllers, 10 s of wave walking at 0.5 m/s): zero slip and contacts = supporting legs
// in a healthy run; a killed supporting leg's locked foot is dragged by the body; a killed leg in
// the air never lands; reset re-establishes the contacts.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "asv/body_motion.hpp"
#include "asv/vehicle_model.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {
namespace {

// The control loop of test_walk_cycle.cpp (supervisor, then every leg, then the reports back).
struct Loop {
  WalkConfig cfg;
  WalkSupervisor sup;
  std::vector<LegController> legs;
  SupervisorTick last;
  Pose prev_pose;  // the pose before the last tick
  PerLeg<LegTickResult> results{};

  Loop() : sup(cfg, Gait::Wave) {
    for (int leg = 1; leg <= kNumLegs; ++leg) legs.emplace_back(leg);
  }
  void step(const DriverInput& in) {
    prev_pose = sup.pose();
    last = sup.step(in);
    for (int leg = 1; leg <= kNumLegs; ++leg) {
      results[leg - 1] = legs[leg - 1].step(leg_tick_command(last, sup, leg));
    }
    for (int leg = 1; leg <= kNumLegs; ++leg) sup.update_leg(leg, results[leg - 1].state, last.tick);
  }
  PerLeg<std::optional<JointValues>> joints() const {
    PerLeg<std::optional<JointValues>> q;
    for (int i = 0; i < kNumLegs; ++i) q[i] = results[i].joints;
    return q;
  }
};

DriverInput wave(double vx) {
  DriverInput d;
  d.gait = Gait::Wave;
  d.vx = vx;
  return d;
}

DriverInput reset_input() {
  DriverInput d;
  d.kind = DriverInput::Kind::Reset;
  d.gait = Gait::Wave;
  return d;
}

constexpr int kTicks = 1000;  // 10 s

TEST(VehicleModel, HealthyWaveWalkHasNoSlipAndContactsAreTheSupportingLegs) {
  Loop loop;
  VehicleModel vm;
  PerLeg<SubPhase> prev_sub;
  prev_sub.fill(SubPhase::Support);
  int touchdowns = 0, liftoffs = 0, band_ticks = 0;
  PerLeg<bool> prev_contact{};
  double max_slip = 0.0;
  for (int k = 1; k <= kTicks; ++k) {
    loop.step(wave(0.5));
    const VehicleSnapshot s = vm.step(loop.last.pose, loop.joints(), loop.last.reset);
    max_slip = std::max(max_slip, s.max_slip);
    for (int i = 0; i < kNumLegs; ++i) {
      const FootState& f = loop.results[i].state;
      ASSERT_TRUE(s.alive[i]);
      // the measured foot is where the leg computed it
      EXPECT_LT((s.foot_earth[i] - f.foot_earth).norm(), 1e-9) << "leg " << i + 1 << " tick " << k;
      EXPECT_LE(s.slip[i], 1e-6) << "leg " << i + 1 << " tick " << k;
      const bool support = f.sub == SubPhase::Support;
      // a supporting foot is in contact; a foot of another sub-phase only while it is inside the
      // 1 mm band: placement's last ticks (the touchdown) and lift-off's first (the period
      // stretches at the tripod switch, so the foot crawls through the band for a few ticks)
      if (support) {
        EXPECT_TRUE(s.contact[i]) << "leg " << i + 1 << " tick " << k;
      } else if (s.contact[i]) {
        EXPECT_TRUE(f.sub == SubPhase::Placement || f.sub == SubPhase::Liftoff) << "leg " << i + 1 << " tick " << k;
        EXPECT_LE(f.foot_earth.z(), 1e-3);
        ++band_ticks;
      } else {
        EXPECT_GT(f.foot_earth.z(), 1e-3 - 1e-9) << "leg " << i + 1 << " tick " << k;
      }
      if (s.contact[i]) {
        EXPECT_TRUE(s.touchdown[i].allFinite());
      } else {
        EXPECT_TRUE(s.touchdown[i].array().isNaN().all());
        EXPECT_EQ(s.slip[i], 0.0);
      }
      touchdowns += s.contact[i] && !prev_contact[i];
      liftoffs += !s.contact[i] && prev_contact[i];
      prev_contact[i] = s.contact[i];
      prev_sub[i] = f.sub;
    }
  }
  EXPECT_LE(max_slip, 1e-6);
  EXPECT_GT(loop.sup.pose().position.x(), 4.5);
  // a real walk: every foot has stepped three times (one tripod is in the air at the end); the
  // first step of each foot is the initial contact
  EXPECT_GE(liftoffs, 6 * 3);
  EXPECT_GE(touchdowns, 6 + liftoffs - 3);
  // the band ticks are few: a handful per touchdown and per lift-off
  EXPECT_LE(band_ticks, 6 * (touchdowns + liftoffs));
  RecordProperty("max_slip", ::testing::PrintToString(max_slip));
  RecordProperty("band_ticks", band_ticks);
}

// Walks to the first tick >= `from` where leg `leg` is in sub-phase `sub`.
int walk_to(Loop& loop, VehicleModel& vm, int from, int leg, SubPhase sub) {
  for (int k = 1; k <= kTicks; ++k) {
    loop.step(wave(0.5));
    if (k >= from && loop.results[leg - 1].state.sub == sub) return k;  // not fed to the model yet
    vm.step(loop.last.pose, loop.joints(), loop.last.reset);
  }
  return -1;
}

TEST(VehicleModel, KilledSupportingLegIsDraggedByTheBody) {
  Loop loop;
  VehicleModel vm;
  // leg 3 supporting in the middle of the walk; its controller dies before this tick's setpoint
  const int kill = walk_to(loop, vm, 300, 3, SubPhase::Support);
  ASSERT_GT(kill, 0);
  ASSERT_TRUE(vm.contact()[2]);
  const Vec3 touchdown = vm.touchdown()[2];
  const Vec3 body_last_alive = loop.prev_pose.position;  // the last tick leg 3 commanded
  const Vec3 body_at_kill = loop.last.pose.position;
  double prev_slip = 0.0;
  for (int k = kill; k <= kTicks; ++k) {
    if (k > kill) loop.step(wave(0.5));  // the control loop goes on unchanged (no containment)
    PerLeg<std::optional<JointValues>> q = loop.joints();
    q[2].reset();  // leg 3 silent: hydraulic lock
    const VehicleSnapshot s = vm.step(loop.last.pose, q, loop.last.reset);
    EXPECT_FALSE(s.alive[2]);
    // the locked foot stays at the body height below the hip: on the ground, dragged along
    ASSERT_TRUE(s.contact[2]) << "tick " << k;
    EXPECT_EQ(s.touchdown[2], touchdown);
    EXPECT_GE(s.slip[2], prev_slip - 1e-12) << "the drag grows with the distance walked, tick " << k;
    prev_slip = s.slip[2];
    for (int i = 0; i < kNumLegs; ++i)
      if (i != 2) {
        EXPECT_LE(s.slip[i], 1e-6) << "healthy leg " << i + 1 << " slipped at tick " << k;
      }
    EXPECT_EQ(s.max_slip, s.slip[2]);
  }
  // the foot moves rigidly with the body (a straight walk: no rotation), so its slip is the body's
  // displacement since the last tick leg 3 was alive: the displacement since the kill plus one
  // tick of motion (5 mm at 0.5 m/s)
  EXPECT_NEAR(loop.last.pose.yaw, 0.0, 1e-12);
  EXPECT_NEAR(prev_slip, (loop.last.pose.position - body_last_alive).norm(), 1e-9);
  const double since_kill = (loop.last.pose.position - body_at_kill).norm();
  EXPECT_GT(since_kill, 2.0);
  EXPECT_NEAR(prev_slip, since_kill, 0.006);
  RecordProperty("drag", ::testing::PrintToString(prev_slip));
}

TEST(VehicleModel, KilledLegInTheAirNeverLands) {
  Loop loop;
  VehicleModel vm;
  const int kill = walk_to(loop, vm, 300, 3, SubPhase::Transfer);
  ASSERT_GT(kill, 0);
  ASSERT_FALSE(vm.contact()[2]);
  for (int k = kill; k <= kTicks; ++k) {
    if (k > kill) loop.step(wave(0.5));
    PerLeg<std::optional<JointValues>> q = loop.joints();
    q[2].reset();
    const VehicleSnapshot s = vm.step(loop.last.pose, q, loop.last.reset);
    EXPECT_FALSE(s.contact[2]) << "tick " << k;
    EXPECT_EQ(s.slip[2], 0.0);
    EXPECT_GT(s.foot_earth[2].z(), 0.3);  // held at lift height (FOOTLIFTHEIGHT 0.4 m)
    EXPECT_LE(s.max_slip, 1e-6) << "tick " << k;
  }
}

TEST(VehicleModel, HeldJointsAreTheLastSetpoint) {
  Loop loop;
  VehicleModel vm;
  for (int k = 1; k <= 50; ++k) {
    loop.step(wave(0.5));
    vm.step(loop.last.pose, loop.joints());
  }
  const JointValues last = loop.results[4].joints;
  loop.step(wave(0.5));
  PerLeg<std::optional<JointValues>> q = loop.joints();
  q[4].reset();
  q[1] = JointValues{std::nan(""), 0.0, 0.0};  // a non-finite setpoint is no setpoint
  const JointValues leg2 = vm.joints()[1];
  const VehicleSnapshot s = vm.step(loop.last.pose, q);
  EXPECT_EQ(s.joints[4].d1, last.d1);
  EXPECT_EQ(s.joints[4].d2, last.d2);
  EXPECT_EQ(s.joints[4].theta, last.theta);
  EXPECT_FALSE(s.alive[4]);
  EXPECT_FALSE(s.alive[1]);
  EXPECT_EQ(s.joints[1].d1, leg2.d1);
  EXPECT_TRUE(s.alive[0]);
}

TEST(VehicleModel, SilentFromTheStartHoldsTheInitialStance) {
  VehicleModel vm;
  PerLeg<std::optional<JointValues>> none{};
  const VehicleSnapshot s = vm.step(Pose{}, none);
  for (int leg = 1; leg <= kNumLegs; ++leg) {
    EXPECT_TRUE(s.contact[leg - 1]) << leg;  // init.c: every foot on its foothold
    EXPECT_LT(std::abs(s.foot_earth[leg - 1].z()), 1e-9);
    EXPECT_EQ(s.slip[leg - 1], 0.0);
  }
}

TEST(VehicleModel, ResetReestablishesContacts) {
  Loop loop;
  VehicleModel vm;
  const int kill = walk_to(loop, vm, 300, 3, SubPhase::Support);
  ASSERT_GT(kill, 0);
  for (int k = kill; k <= 600; ++k) {
    if (k > kill) loop.step(wave(0.5));
    PerLeg<std::optional<JointValues>> q = loop.joints();
    q[2].reset();
    vm.step(loop.last.pose, q);
  }
  ASSERT_GT(vm.touchdown()[2].x(), -10.0);
  // the leg is back (a restarted controller) and the supervisor resets: the body jumps back to
  // the init pose, every leg to init.c's feet
  loop.step(reset_input());
  ASSERT_TRUE(loop.last.reset);
  {
    VehicleModel without = vm;  // what a model that missed the reset would report
    const VehicleSnapshot bad = without.step(loop.last.pose, loop.joints(), false);
    EXPECT_GT(bad.max_slip, 1.0);
  }
  const VehicleSnapshot s = vm.step(loop.last.pose, loop.joints(), true);
  EXPECT_LE(s.max_slip, 1e-6);
  for (int i = 0; i < kNumLegs; ++i) {
    EXPECT_TRUE(s.contact[i]) << "leg " << i + 1;  // init.c stance: every foot on the ground
    EXPECT_LT((s.touchdown[i] - initial_foot_state(i + 1).foot_earth).norm(), 1e-6) << "leg " << i + 1;
  }
  // and it walks on without slip
  for (int k = 0; k < 300; ++k) {
    loop.step(wave(0.5));
    const VehicleSnapshot t = vm.step(loop.last.pose, loop.joints(), loop.last.reset);
    EXPECT_LE(t.max_slip, 1e-6) << k;
  }
}

TEST(VehicleModel, LooksLikeReset) {
  Pose far;
  far.position = Vec3(3.0, 0.5, 1.6);
  EXPECT_TRUE(looks_like_reset(far, Pose{}));
  Pose near;
  near.position = Vec3(0.005, 0.0, 1.6);
  EXPECT_FALSE(looks_like_reset(near, Pose{}));  // a start from rest
  Pose moved = Pose{};
  moved.position.x() = 0.01;
  EXPECT_FALSE(looks_like_reset(far, moved));
}

}  // namespace
}  // namespace asv
