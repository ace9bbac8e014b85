// Tests for walk_restore.cpp: a restarted supervisor's WalkSupervisor, rebuilt from a snapshot of
// another one mid-walk (its tick, pose, period, phases and the legs' states), holds every leg, and
// after the planned resume walks on with the same legs: no foot moves at the restart, and in FTL
// every follower still steps into the foothold its leader left.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "asv/body_motion.hpp"
#include "asv/leg_phase.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {
namespace {

struct Walk {
  WalkConfig cfg;
  WalkSupervisor sup;
  std::vector<LegController> legs;
  SupervisorTick last;
  explicit Walk(Gait g) : sup(cfg, g) {
    for (int leg = 1; leg <= kNumLegs; ++leg) legs.emplace_back(leg);
  }
  void step(const DriverInput& in) {
    last = sup.step(in);
    for (int leg = 1; leg <= kNumLegs; ++leg) {
      const LegTickResult r = legs[leg - 1].step(leg_tick_command(last, sup, leg));
      sup.update_leg(leg, r.state, last.tick);
    }
  }
};

DriverInput motion(Gait g) {
  DriverInput in;
  in.kind = DriverInput::Kind::Motion;
  in.gait = g;
  if (g == Gait::Wave)
    in.vx = 0.4;
  else
    in.speed = 0.4;
  return in;
}

WalkSnapshot snapshot_of(const WalkSupervisor& s, const SupervisorTick& t) {
  WalkSnapshot w;
  w.tick = s.tick();
  w.gait = s.gait();
  w.pose = s.pose();
  w.period = t.period;
  w.direction = t.direction;
  w.body_phase = t.body_phase;
  w.phase = t.phase;
  for (int leg = 1; leg <= kNumLegs; ++leg) w.legs[leg - 1] = s.leg(leg);
  return w;
}

TEST(PoseFromH, InvertsTheHomogeneousTransform) {
  Pose p;
  p.position = Vec3(1.25, -0.5, 1.9);
  p.roll = 0.03, p.pitch = -0.02, p.yaw = 2.5;
  const Pose q = pose_from_h(homogeneous_transform(p));
  EXPECT_NEAR(q.position.x(), 1.25, 1e-12);
  EXPECT_NEAR(q.position.z(), 1.9, 1e-12);
  EXPECT_NEAR(q.roll, 0.03, 1e-12);
  EXPECT_NEAR(q.pitch, -0.02, 1e-12);
  EXPECT_NEAR(q.yaw, 2.5, 1e-12);
}

TEST(WalkRestore, RejectsASnapshotThatCannotBeWalkedOn) {
  WalkSupervisor s(WalkConfig{}, Gait::Wave);
  WalkSnapshot w;
  w.period = std::nan("");
  EXPECT_THROW(s.restore(w), std::invalid_argument);
  w.period = 1.0;
  w.body_phase = 1.0;
  EXPECT_THROW(s.restore(w), std::invalid_argument);
  w.body_phase = 0.5;
  w.legs[2].state.foothold = Vec3::Constant(std::nan(""));
  try {
    s.restore(w);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("leg 3"), std::string::npos) << e.what();
  }
}

// Walk for `ticks`, "kill" the supervisor, rebuild a fresh one from the snapshot with the same legs,
// hold until every foot stands, resume and walk on.
void restart_and_walk_on(Gait g, int ticks) {
  Walk a(g);
  const DriverInput in = motion(g);
  for (int k = 0; k < ticks; ++k) a.step(in);
  const WalkSnapshot w = snapshot_of(a.sup, a.last);
  PerLeg<Vec3> before;
  for (int i = 0; i < kNumLegs; ++i) before[i] = a.sup.leg(i + 1).state.foot_earth;

  WalkSupervisor b(a.cfg, Gait::Wave);  // a fresh process: built for the other gait, tick 0
  b.restore(w);
  EXPECT_EQ(b.tick(), ticks);
  EXPECT_EQ(b.gait(), g);
  b.begin_containment();
  ASSERT_TRUE(b.containment());
  // the first rebuilt tick: the body stands (rates zero), phases frozen, every leg ordered to hold
  SupervisorTick t = b.step(in);
  EXPECT_EQ(t.tick, ticks + 1);
  EXPECT_TRUE(t.containment);
  EXPECT_DOUBLE_EQ(t.pose.position.x(), w.pose.position.x());
  for (int i = 0; i < kNumLegs; ++i) EXPECT_DOUBLE_EQ(t.phase[i], w.phase[i]);
  for (int i = 2; i < kNumLegs; ++i) EXPECT_EQ(t.follow_target[i], w.legs[i - 2].state.old_foothold);
  double max_support_move = 0.0;
  for (int leg = 1; leg <= kNumLegs; ++leg) {
    const LegTickResult r = a.legs[leg - 1].step(leg_tick_command(t, b, leg));
    if (w.legs[leg - 1].state.sub == SubPhase::Support)
      max_support_move = std::max(max_support_move, (r.state.foot_earth - before[leg - 1]).norm());
    b.update_leg(leg, r.state, t.tick);
  }
  EXPECT_LT(max_support_move, 1e-9);  // no foot jump: a supporting foot stays where it stood
  // hold until every foot stands, then the planned resume
  int n = 0;
  while (b.supporting_mask() != 63 && n++ < 500) {
    t = b.step(in);
    for (int leg = 1; leg <= kNumLegs; ++leg)
      b.update_leg(leg, a.legs[leg - 1].step(leg_tick_command(t, b, leg)).state, t.tick);
  }
  ASSERT_EQ(b.supporting_mask(), 63);
  b.resume();
  ASSERT_FALSE(b.containment());
  const double x0 = b.pose().position.x();
  // walk on for two cycles: in FTL every follower's touchdown is on its leader's abandoned foothold
  double worst = 0.0;
  int touchdowns = 0;
  PerLeg<SubPhase> prev;
  PerLeg<std::vector<Vec3>> left;  // every foothold each leg abandoned, before and after the restart
  for (int i = 0; i < kNumLegs; ++i) {
    prev[i] = b.leg(i + 1).state.sub;
    left[i].push_back(w.legs[i].state.old_foothold);
    left[i].push_back(w.legs[i].state.foothold);
  }
  for (int k = 0; k < 400; ++k) {
    t = b.step(in);
    for (int leg = 1; leg <= kNumLegs; ++leg) {
      const LegTickResult r = a.legs[leg - 1].step(leg_tick_command(t, b, leg));
      if (r.state.old_foothold != left[leg - 1].back()) left[leg - 1].push_back(r.state.old_foothold);
      if (g == Gait::Ftl && leg >= 3 && prev[leg - 1] != SubPhase::Support && r.state.sub == SubPhase::Support) {
        double d = 1e9;  // to the nearest foothold its leader (leg - 2) left
        for (const Vec3& f : left[leg - 3]) d = std::min(d, (r.state.foothold - f).head<2>().norm());
        worst = std::max(worst, d);
        ++touchdowns;
      }
      prev[leg - 1] = r.state.sub;
      b.update_leg(leg, r.state, t.tick);
    }
  }
  EXPECT_GT(b.pose().position.x() - x0, 0.5) << "walks on";
  if (g == Gait::Ftl) {
    EXPECT_GE(touchdowns, 4);
    EXPECT_LT(worst, 1e-9) << "a follower missed its leader's foothold";
  }
}

TEST(WalkRestore, WaveWalksOnWithoutAFootJump) { restart_and_walk_on(Gait::Wave, 437); }
TEST(WalkRestore, FtlKeepsTheFootholdChain) { restart_and_walk_on(Gait::Ftl, 463); }

}  // namespace
}  // namespace asv
