// Tests for walk_cycle.{hpp,cpp}: the WalkSupervisor and six LegControllers run in a loop without
// LCM (the glue the supervisor/ and leg_controller/ nodes provide is written here): wave walk at
// vx 0.5 m/s for 10 s, tripod support at every tick, stationary supporting feet, Reset, and the
// rebuild of a leg controller from the supervisor's echo.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "asv/body_motion.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {
namespace {

struct Loop {
  WalkConfig cfg;
  WalkSupervisor sup;
  std::vector<LegController> legs;
  SupervisorTick last;
  PerLeg<LegTickResult> results{};
  PerLeg<LegTickCommand> cmds{};

  explicit Loop(Gait g = Gait::Wave) : sup(cfg, g) {
    for (int leg = 1; leg <= kNumLegs; ++leg) legs.emplace_back(leg);
  }

  static LegTickCommand command(const SupervisorTick& t, const WalkSupervisor& sup, int leg) {
    return leg_tick_command(t, sup, leg);
  }

  // one tick: supervisor, then every leg, then the legs' reports back to the supervisor
  void step(const DriverInput& in) {
    last = sup.step(in);
    for (int leg = 1; leg <= kNumLegs; ++leg) cmds[leg - 1] = command(last, sup, leg);
    for (int leg = 1; leg <= kNumLegs; ++leg) {
      results[leg - 1] = legs[leg - 1].step(cmds[leg - 1]);
      sup.update_leg(leg, results[leg - 1].state, last.tick);
    }
  }
};

DriverInput wave(double vx, double vy = 0.0, double wz = 0.0) {
  DriverInput d;
  d.kind = DriverInput::Kind::Motion;
  d.gait = Gait::Wave;
  d.vx = vx;
  d.vy = vy;
  d.wz = wz;
  return d;
}

bool same_state(const FootState& a, const FootState& b) {
  return a.sub == b.sub && a.foot_earth == b.foot_earth && a.foot_body == b.foot_body && a.target == b.target &&
         a.foothold == b.foothold && a.old_foothold == b.old_foothold;
}

TEST(WalkCycle, WaveWalkTenSecondsAtHalfMetrePerSecond) {
  Loop loop;
  PerLeg<FootState> prev;
  for (int leg = 1; leg <= 6; ++leg) prev[leg - 1] = loop.sup.leg(leg).state;
  int decel_ticks = 0, cwv_ticks = 0, ik_errors = 0;
  for (int k = 1; k <= 1000; ++k) {
    loop.step(wave(0.5));
    decel_ticks += loop.last.warn_decel ? 1 : 0;
    cwv_ticks += loop.last.warn_cwv ? 1 : 0;
    int n_support = 0;
    PerLeg<bool> sup{};
    for (int i = 0; i < 6; ++i) {
      const FootState& s = loop.results[i].state;
      sup[i] = s.sub == SubPhase::Support;
      n_support += sup[i] ? 1 : 0;
      ik_errors += loop.results[i].ik_domain_error ? 1 : 0;
      // a foot in support in two consecutive ticks has not moved in the earth frame
      if (sup[i] && prev[i].sub == SubPhase::Support) {
        EXPECT_LT((s.foot_earth - prev[i].foot_earth).norm(), 1e-9) << "leg " << i + 1 << " slipped at tick " << k;
      }
      ASSERT_TRUE(s.foot_earth.allFinite()) << k;
      prev[i] = s;
    }
    EXPECT_GE(n_support, 3) << "tick " << k;
    const bool tripod_a = sup[0] && sup[3] && sup[4];  // (1, 4, 5)
    const bool tripod_b = sup[1] && sup[2] && sup[5];  // (2, 3, 6)
    EXPECT_TRUE(tripod_a || tripod_b) << "no full tripod in support at tick " << k;
    EXPECT_GT(loop.sup.stability_margin(), 0.0) << k;
  }
  // x(t) = 0.5 (t - tau2 (1 - e^{-t/tau2})) ~ 0.5 (10 - 0.25) = 4.875 m after 10 s (3 %)
  const double x = loop.sup.pose().position.x();
  EXPECT_NEAR(x, 0.5 * (10.0 - 0.25), 0.03 * 4.875) << "decelerated ticks " << decel_ticks;
  EXPECT_NEAR(loop.sup.pose().position.y(), 0.0, 1e-9);
  EXPECT_NEAR(loop.sup.pose().position.z(), 1.60, 1e-9);
  EXPECT_NEAR(loop.sup.pose().yaw, 0.0, 1e-12);
  EXPECT_NEAR(loop.last.t, 10.0, 1e-12);
  EXPECT_EQ(loop.last.tick, 1000);
  EXPECT_EQ(ik_errors, 0);
  // the walk is a real walk: the cycle period is finite and each tripod has swung
  EXPECT_LT(std::abs(loop.last.period), 100.0);
  RecordProperty("decel_ticks", decel_ticks);
  RecordProperty("cwv_ticks", cwv_ticks);
}

TEST(WalkCycle, ResetReinitialises) {
  Loop loop;
  for (int k = 0; k < 300; ++k) loop.step(wave(0.5, 0.1, 0.1));
  ASSERT_GT(loop.sup.pose().position.x(), 0.5);
  DriverInput r;
  r.kind = DriverInput::Kind::Reset;
  r.gait = Gait::Wave;
  loop.last = loop.sup.step(r);
  EXPECT_TRUE(loop.last.reset);
  // init.c pose: (0, 0, 1.6), level, at rest; reset then one tick at rest keeps it exactly
  EXPECT_EQ(loop.last.pose.position, Vec3(0.0, 0.0, 1.60));
  EXPECT_EQ(loop.last.pose.roll, 0.0);
  EXPECT_EQ(loop.last.pose.pitch, 0.0);
  EXPECT_EQ(loop.last.pose.yaw, 0.0);
  EXPECT_EQ(loop.last.rates.trans, Vec3::Zero());
  EXPECT_EQ(loop.last.rates.rot, Vec3::Zero());
  // the supervisor's copies of the legs are init.c's
  for (int leg = 1; leg <= 6; ++leg) EXPECT_TRUE(same_state(loop.sup.leg(leg).state, initial_foot_state(leg))) << leg;
  // the legs, told to reset, start from initial_foot_state: tripod (1,4,5) supports at the initial
  // feet; (2,3,6) begins lift-off at a standing period (1e6 s), i.e. has moved by < 1e-6 m
  for (int leg = 1; leg <= kNumLegs; ++leg) {
    LegTickCommand c = Loop::command(loop.last, loop.sup, leg);
    EXPECT_TRUE(c.reset);
    loop.results[leg - 1] = loop.legs[leg - 1].step(c);
    loop.sup.update_leg(leg, loop.results[leg - 1].state, loop.last.tick);
    const FootState init = initial_foot_state(leg);
    const FootState& s = loop.results[leg - 1].state;
    EXPECT_EQ(s.foothold, init.foothold) << leg;
    EXPECT_EQ(s.old_foothold, init.old_foothold) << leg;
    EXPECT_LT((s.foot_earth - init.foot_earth).norm(), 1e-6) << leg;
    // NB init.c itself is inconsistent: footpos = fh (centre +- LENGTH/12 in x, L1498-L1517) but
    // b_footpos = the CWV centre (L1529-L1531); after one tick b_footpos = invh * footpos again.
    EXPECT_NEAR((init.foot_body - transform_point(loop.last.invh, init.foot_earth)).norm(), 3.10 / 12.0, 1e-12);
    EXPECT_LT((s.foot_body - transform_point(loop.last.invh, s.foot_earth)).norm(), 1e-12) << leg;
    if (leg == 1 || leg == 4 || leg == 5) {
      EXPECT_EQ(s.sub, SubPhase::Support) << leg;
      EXPECT_EQ(s.foot_earth, init.foot_earth) << leg;
    }
  }
  // and it walks again from there
  for (int k = 0; k < 200; ++k) loop.step(wave(0.5));
  EXPECT_GT(loop.sup.pose().position.x(), 0.3);
  EXPECT_LT(loop.sup.pose().position.x(), 1.0);
}

TEST(WalkCycle, LegControllerRebuiltFromEchoContinuesIdentically) {
  Loop loop;
  for (int k = 0; k < 173; ++k) loop.step(wave(0.5, 0.05, 0.05));
  // fresh controllers for legs 2 and 5, given the supervisor's echo of the originals
  std::vector<LegController> fresh;
  fresh.emplace_back(2);
  fresh.emplace_back(5);
  EXPECT_FALSE(fresh[0].has_state());
  for (int k = 0; k < 100; ++k) {
    loop.step(wave(0.5, 0.05, 0.05));
    for (int j = 0; j < 2; ++j) {
      const int leg = j == 0 ? 2 : 5;
      const LegTickResult r = fresh[j].step(loop.cmds[leg - 1]);
      const LegTickResult& o = loop.results[leg - 1];
      EXPECT_EQ(r.rebuilt, k == 0) << k;
      EXPECT_TRUE(same_state(r.state, o.state)) << "leg " << leg << " diverged at tick " << k;
      EXPECT_EQ(r.joints.d1, o.joints.d1);
      EXPECT_EQ(r.joints.d2, o.joints.d2);
      EXPECT_EQ(r.joints.theta, o.joints.theta);
      EXPECT_EQ(r.linkage.has_value(), o.linkage.has_value());
      EXPECT_EQ(r.outside_cwv, o.outside_cwv);
      EXPECT_EQ(r.ik_domain_error, o.ik_domain_error);
    }
  }
  // the originals were never rebuilt after their first tick
  EXPECT_FALSE(loop.results[1].rebuilt);
}

struct BackwardRun {
  double x = 0.0;
  WaveDirection dir = WaveDirection::Forward;
  double period = 0.0;
  int no_tripod = 0, slips = 0;
  double min_foot_z = 0.0;
};

BackwardRun walk_backward() {
  // vx = -0.05 m/s (|v| < OUTER_LIMIT, vx < -INNER_LIMIT): the backward wave direction
  Loop loop;
  BackwardRun out;
  PerLeg<FootState> prev;
  for (int leg = 1; leg <= 6; ++leg) prev[leg - 1] = loop.sup.leg(leg).state;
  for (int k = 1; k <= 1000; ++k) {
    loop.step(wave(-0.05));
    bool a = true, b = true;
    for (int i = 0; i < 6; ++i) {
      const FootState& s = loop.results[i].state;
      const bool su = s.sub == SubPhase::Support;
      ((i == 0 || i == 3 || i == 4) ? a : b) &= su;
      if (su && prev[i].sub == SubPhase::Support && (s.foot_earth - prev[i].foot_earth).norm() > 1e-9) ++out.slips;
      out.min_foot_z = std::min(out.min_foot_z, s.foot_earth.z());
      prev[i] = s;
    }
    out.no_tripod += (a || b) ? 0 : 1;
  }
  out.x = loop.sup.pose().position.x();
  out.dir = loop.last.direction;
  out.period = loop.last.period;
  return out;
}

TEST(WalkCycle, SlowBackwardWaveWalk) {
  const BackwardRun r = walk_backward();
  EXPECT_EQ(r.dir, WaveDirection::Backward);
  EXPECT_LT(r.period, 0.0);                                // the backward period is negative
  EXPECT_NEAR(r.x, -0.05 * (10.0 - 0.25), 0.03 * 0.4875);  // -0.4875 m within 3 %
  EXPECT_EQ(r.no_tripod, 0);
  EXPECT_EQ(r.slips, 0);
}

// Regression: when the direction switches to Backward (tick 9 here) the
// tripod (2,3,6), just lifted ~0.008 m in forward lift-off, is re-read as late placement
// ((1 - phase)/(1 - beta) ~ 1) and gets the placement target footpos.z - FOOTLIFTHEIGHT = -0.39 m:
// without the ground clamp of the placement target (docs/ocr_readings.md #13) the feet were driven
// into the ground.
TEST(WalkCycle, DirectionSwitchKeepsFeetAboveGround) {
  const BackwardRun r = walk_backward();
  EXPECT_GE(r.min_foot_z, -1e-9);  // actual: about -0.39 m
}

TEST(WalkCycle, StandingStillStaysStill) {
  // no command: the body stays at (0, 0, 1.6); the supporting tripod never moves
  Loop loop;
  DriverInput stop;
  stop.kind = DriverInput::Kind::Stop;
  for (int k = 0; k < 300; ++k) loop.step(stop);
  EXPECT_EQ(loop.sup.pose().position, Vec3(0.0, 0.0, 1.60));
  for (int leg : {1, 4, 5}) {
    EXPECT_EQ(loop.results[leg - 1].state.sub, SubPhase::Support);
    EXPECT_EQ(loop.results[leg - 1].state.foot_earth, initial_foot_state(leg).foot_earth);
  }
}

}  // namespace
}  // namespace asv
