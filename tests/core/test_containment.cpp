// Containment and planned resume (docs/fault_tolerance.md) in the pure library: the hold
// trajectory, the frozen phases and zero ordered rates of WalkSupervisor, a locked leg's foot
// moving with the body, and which tripod lifts first after resume().
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "asv/foot_trajectory.hpp"
#include "asv/leg_phase.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {
namespace {

DriverInput walk(double vx) {
  DriverInput in;
  in.kind = DriverInput::Kind::Motion;
  in.gait = Gait::Wave;
  in.vx = vx;
  return in;
}

DriverInput ftl(double speed) {
  DriverInput in;
  in.kind = DriverInput::Kind::Motion;
  in.gait = Gait::Ftl;
  in.speed = speed;
  return in;
}

struct Loop {
  WalkConfig cfg;
  WalkSupervisor sup;
  std::vector<LegController> legs;
  SupervisorTick last;
  PerLeg<bool> dead{};
  explicit Loop(Gait g = Gait::Wave) : sup(cfg, g) {
    for (int leg = 1; leg <= kNumLegs; ++leg) legs.emplace_back(leg);
  }
  void step(const DriverInput& in) {
    for (int leg = 1; leg <= kNumLegs; ++leg)
      if (dead[leg - 1]) sup.set_locked(leg);
    last = sup.step(in);
    for (int leg = 1; leg <= kNumLegs; ++leg) {
      if (dead[leg - 1]) continue;
      const LegTickResult r = legs[leg - 1].step(leg_tick_command(last, sup, leg));
      sup.update_leg(leg, r.state, last.tick);
    }
  }
};

TEST(HoldTrajectory, PlacementSpeedIsTheListingsForThePeriod) {
  // FOOTLIFTHEIGHT 0.4 m over (1 - 0.8)(1 - 0.5) T
  EXPECT_NEAR(hold_placement_speed(2.0), 0.4 / (0.2 * 0.5 * 2.0), 1e-12);
  EXPECT_NEAR(hold_placement_speed(-2.0), hold_placement_speed(2.0), 1e-12);
  EXPECT_NEAR(hold_placement_speed(thesis::kLongTime), 0.4 / (0.2 * 0.5 * 10.0), 1e-12);  // clamped to 10 s
  EXPECT_NEAR(hold_placement_speed(0.1), 0.4 / (0.2 * 0.5 * 0.8), 1e-12);                 // clamped to 0.8 s
}

TEST(HoldTrajectory, SupportStaysAndAFootInTheAirGoesStraightDown) {
  FootTickInput in;
  in.h = Mat4::Identity();
  in.h(0, 3) = 0.3;  // the body moved 0.3 m forward
  in.invh = in.h.inverse();
  in.dt = 0.01;
  FootState s = initial_foot_state(1);
  const FootState held = hold_trajectory(s, in, 1.0);
  EXPECT_EQ(held.sub, SubPhase::Support);
  EXPECT_EQ(held.foot_earth, s.foot_earth);
  EXPECT_NEAR(held.foot_body.x(), s.foot_earth.x() - 0.3, 1e-12);

  FootState air = s;
  air.sub = SubPhase::Transfer;
  air.foot_earth = Vec3(2.0, 0.9, 0.25);
  int ticks = 0;
  while (air.sub != SubPhase::Support && ticks < 100) {
    air = hold_trajectory(air, in, 1.0);
    ++ticks;
    EXPECT_DOUBLE_EQ(air.foot_earth.x(), 2.0);
    EXPECT_DOUBLE_EQ(air.foot_earth.y(), 0.9);
  }
  EXPECT_EQ(ticks, 25);  // 0.25 m at 1 m/s, 10 ms ticks
  EXPECT_EQ(air.foot_earth.z(), 0.0);
  EXPECT_EQ(air.foothold, s.foothold);  // fh kept: the interrupted step goes on to it at the resume
}

TEST(Containment, ZeroRatesThroughTheFiltersAndFrozenPhases) {
  Loop l;
  for (int k = 0; k < 300; ++k) l.step(walk(0.5));
  const double vx0 = l.last.rates.trans.x();
  ASSERT_NEAR(vx0, 0.5, 0.01);
  const PerLeg<double> phase0 = l.last.phase;
  l.sup.begin_containment();
  l.step(walk(0.5));
  EXPECT_TRUE(l.last.containment);
  EXPECT_EQ(l.last.phase, phase0);
  // first-order filter with TIME_CONSTANT_2 = 0.25 s: one tick takes dt/tau of the rate
  EXPECT_NEAR(l.last.rates.trans.x(), vx0 * (1.0 - 0.01 / 0.25), 1e-3);
  EXPECT_GT(l.last.rates.trans.x(), 0.4);  // no jump
  for (int k = 0; k < 400; ++k) l.step(walk(0.5));
  EXPECT_LT(l.last.rates.trans.norm(), 1e-3);
  EXPECT_EQ(l.last.phase, phase0);
  for (int leg = 1; leg <= kNumLegs; ++leg) EXPECT_EQ(l.sup.leg(leg).state.sub, SubPhase::Support) << leg;
}

TEST(Containment, ALockedSupportingFootIsDraggedByTheStoppingDistance) {
  Loop l;
  int k = 0;
  for (; k < 300; ++k) l.step(walk(0.5));
  // a supporting leg
  int victim = 0;
  for (int leg = 1; leg <= kNumLegs && !victim; ++leg)
    if (l.sup.leg(leg).state.sub == SubPhase::Support) victim = leg;
  ASSERT_GT(victim, 0);
  const Vec3 stood = l.sup.leg(victim).state.foot_earth;
  const double x0 = l.sup.pose().position.x();
  l.dead[victim - 1] = true;
  l.sup.begin_containment();
  for (int j = 0; j < 400; ++j) l.step(walk(0.5));
  const double stopping = l.sup.pose().position.x() - x0;
  const Vec3 now = l.sup.leg(victim).state.foot_earth;
  EXPECT_GT(stopping, 0.05);
  EXPECT_NEAR((now - stood).norm(), stopping, 1e-6);  // fixed in the body frame
  // the margin without the lost leg is computed over the remaining five
  EXPECT_GT(l.sup.stability_margin(1 << (victim - 1)), 0.0);
}

TEST(Containment, ResumeLiftsTheSupportingTripodWhenTheOtherWasAlreadyInPlacement) {
  Loop l;
  // walk until the tripod in the air is in its placement (over its footholds: its step is done)
  for (int k = 0; k < 2000; ++k) {
    l.step(walk(0.5));
    const SubPhaseOf sp = sub_phase_of(l.last.phase[0], l.last.period);
    if (k > 300 && sp.sub == SubPhase::Placement) break;
  }
  ASSERT_NE(sub_phase_of(l.last.phase[0], l.last.period).sub, SubPhase::Support);
  // leg 1's tripod is being placed: the other tripod (legs 2, 3, 6), late in support, lifts first
  l.sup.begin_containment();
  for (int k = 0; k < 300; ++k) l.step(walk(0.5));
  l.sup.resume();
  EXPECT_FALSE(l.sup.containment());
  int lifted = 0;
  for (int k = 0; k < 400 && !lifted; ++k) {
    l.step(walk(0.5));
    for (int leg = 1; leg <= kNumLegs; ++leg)
      if (l.sup.leg(leg).state.sub != SubPhase::Support) lifted = leg;
  }
  EXPECT_TRUE(lifted == 2 || lifted == 3 || lifted == 6) << lifted;
}

TEST(Containment, ResumeLiftsTheTripodThatWasInTheAirToFinishItsStep) {
  Loop l;
  for (int k = 0; k < 2000; ++k) {
    l.step(walk(0.5));
    const SubPhaseOf sp = sub_phase_of(l.last.phase[0], l.last.period);
    if (k > 300 && sp.sub == SubPhase::Liftoff) break;
  }
  ASSERT_EQ(sub_phase_of(l.last.phase[0], l.last.period).sub, SubPhase::Liftoff);
  l.sup.begin_containment();
  for (int k = 0; k < 300; ++k) l.step(walk(0.5));
  l.sup.resume();
  int lifted = 0;
  for (int k = 0; k < 400 && !lifted; ++k) {
    l.step(walk(0.5));
    for (int leg = 1; leg <= kNumLegs; ++leg)
      if (l.sup.leg(leg).state.sub != SubPhase::Support) lifted = leg;
  }
  EXPECT_TRUE(lifted == 1 || lifted == 4 || lifted == 5) << lifted;
}

TEST(Containment, FtlInterruptedStepFinishesOnTheSameFootholdsAtTheResume) {
  Loop l(Gait::Ftl);
  // walk until leg 3 (a follower) is in the middle of its transfer
  for (int k = 0; k < 3000; ++k) {
    l.step(ftl(0.5));
    const SubPhaseOf sp = sub_phase_of(l.last.phase[2], l.last.period);
    if (k > 500 && sp.sub == SubPhase::Transfer && sp.transfer_phase > 0.4) break;
  }
  ASSERT_EQ(l.sup.leg(3).state.sub, SubPhase::Transfer);
  const Vec3 fh = l.sup.leg(3).state.foothold;         // oldfh of leg 1: its follow target
  const Vec3 oldfh = l.sup.leg(3).state.old_foothold;  // where leg 3 stood
  ASSERT_NEAR(fh.x(), l.sup.leg(1).state.old_foothold.x(), 1e-12);
  l.sup.begin_containment();
  for (int k = 0; k < 300; ++k) l.step(ftl(0.5));
  // put down short of its foothold, which it keeps
  EXPECT_EQ(l.sup.leg(3).state.sub, SubPhase::Support);
  EXPECT_GT((l.sup.leg(3).state.foot_earth - fh).head<2>().norm(), 0.05);
  EXPECT_EQ(l.sup.leg(3).state.foothold, fh);
  l.sup.resume();
  // leg 3's tripod lifts first and lands on the same foothold; oldfh is still the real one
  bool lifted = false;
  for (int k = 0; k < 400; ++k) {
    l.step(ftl(0.5));
    const FootState& st = l.sup.leg(3).state;
    if (st.sub != SubPhase::Support) lifted = true;
    if (lifted && st.sub == SubPhase::Support) break;
  }
  ASSERT_TRUE(lifted);
  const FootState& st = l.sup.leg(3).state;
  EXPECT_EQ(st.sub, SubPhase::Support);
  EXPECT_NEAR(st.foot_earth.x(), fh.x(), 1e-12);
  EXPECT_NEAR(st.foot_earth.y(), fh.y(), 1e-12);
  EXPECT_EQ(st.old_foothold, oldfh);
}

}  // namespace
}  // namespace asv
