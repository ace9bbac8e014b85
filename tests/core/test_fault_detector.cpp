// FaultDetector (docs/fault_tolerance.md, "Detection" and "Recovery") driven tick by tick: the
// missed-state limit, each realtime allowance with its rule on and off and the real fault it does
// not excuse, heartbeat timeouts, invalid states, a leg reporting itself faulty, recovery and the
// safe-stop decision.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "asv/fault_detector.hpp"

namespace asv {
namespace {

using Kind = FaultNotice::Kind;

// A valid state of `leg` for `tick`: init.c's foot, joints in the middle of their ranges.
LegStateSample state(int leg, int64_t tick, SubPhase sub = SubPhase::Support) {
  const FootState f = initial_foot_state(leg);
  const JointLimits& L = joint_limits(leg);
  LegStateSample s;
  s.leg = leg;
  s.tick = tick;
  s.sub_phase = static_cast<int>(sub);
  s.foot_earth = f.foot_earth;
  s.foot_body = f.foot_body;
  s.target = f.target;
  s.foothold = f.foothold;
  s.old_foothold = f.old_foothold;
  s.joints = JointValues{(L.d1.min + L.d1.max) / 2, (L.d2.min + L.d2.max) / 2, (L.theta.min + L.theta.max) / 2};
  return s;
}

BodyRates rates(double v) {
  BodyRates r;
  r.trans.x() = v;
  return r;
}

// One run: a detector, a monotonic clock, the supervisor's copy of each leg's tick, and every
// notice in order.
struct Script {
  explicit Script(const FaultDetectorConfig& c) : det(c), period_us(std::llround(c.dt * 1e6)) {}

  FaultDetector det;
  int64_t period_us;
  int64_t now = 1000000;  // monotonic [us]
  int64_t k = 0;          // current tick
  PerLeg<int64_t> last{};
  std::vector<FaultNotice> notices;

  void collect() {
    for (FaultNotice& n : det.take_notices()) notices.push_back(std::move(n));
  }
  void begin(int64_t late_us = 0) {
    det.begin_tick(++k, now + late_us);
    collect();
  }
  LegStateVerdict answer(int leg, int64_t tick, SubPhase sub = SubPhase::Support, bool faulty = false) {
    LegStateSample s = state(leg, tick, sub);
    s.reports_faulty = faulty;
    return send(leg, s);
  }
  LegStateVerdict send(int leg, const LegStateSample& s) {
    const LegStateVerdict v = det.on_leg_state(leg, s, last[leg - 1]);
    if (v.update) last[leg - 1] = s.tick;
    collect();
    return v;
  }
  // Every leg not in `silent` (bit leg-1) answers the current tick.
  void answer_all(int silent = 0, SubPhase sub = SubPhase::Support) {
    for (int leg = 1; leg <= kNumLegs; ++leg)
      if (!(silent & (1 << (leg - 1)))) answer(leg, k, sub);
  }
  // asv_sim / lockstep: the tick's end, the safe-stop decision, the next tick.
  void sim_tick(int silent = 0, double body_rate = 0.5, SubPhase sub = SubPhase::Support) {
    answer_all(silent, sub);
    det.boundary();
    collect();
    det.tick_processed(rates(body_rate), 0x3f);
    collect();
    begin();
  }
  // Realtime: the legs answer 2 ms into the tick, the timers run, the boundary a tick after the
  // command (`late_us` later for the next command: the supervisor descheduled).
  void rt_tick(int silent = 0, int64_t late_us = 0) {
    const int64_t boundary = now + period_us;
    now += 2000;
    answer_all(silent);
    for (; now < boundary; now += 500) poll();
    now = boundary;
    poll();
    det.realtime_boundary(now);
    collect();
    det.tick_processed(rates(0.5), 0x3f);
    collect();
    begin(late_us);
  }
  void poll() {
    det.poll(now);
    collect();
  }
  int count(Kind kind, int leg = 0) const {
    int n = 0;
    for (const auto& x : notices) n += x.kind == kind && (leg == 0 || x.leg == leg);
    return n;
  }
  const FaultNotice* first(Kind kind, int leg = 0) const {
    for (const auto& x : notices)
      if (x.kind == kind && (leg == 0 || x.leg == leg)) return &x;
    return nullptr;
  }
  // The tick of the first fault of `leg` (-1: none).
  int64_t fault_tick(int leg) const {
    const FaultNotice* n = first(Kind::LegFault, leg);
    return n ? n->tick : -1;
  }
};

FaultDetectorConfig sim_config() {
  FaultDetectorConfig c;
  c.dt = 0.01;
  return c;
}

FaultDetectorConfig realtime_config() {
  FaultDetectorConfig c = sim_config();
  c.realtime = true;
  return c;
}

constexpr int kLeg4 = 1 << 3;

// ---------------------------------------------------------------- missed-state limit

TEST(FaultDetectorMisses, TheSecondConsecutiveMissMakesALegFaulty) {
  Script s(sim_config());
  s.begin();
  for (int i = 0; i < 5; ++i) s.sim_tick();
  EXPECT_EQ(s.det.faulty_mask(), 0);
  s.sim_tick(kLeg4);  // tick 6: one miss
  EXPECT_EQ(s.det.faulty_mask(), 0);
  EXPECT_EQ(s.det.leg(4).missed, 1);
  s.sim_tick(kLeg4);  // tick 7: the second
  EXPECT_EQ(s.det.faulty_mask(), kLeg4);
  ASSERT_EQ(s.count(Kind::LegFault), 1);
  EXPECT_EQ(s.fault_tick(4), 7);
  EXPECT_EQ(s.first(Kind::LegFault)->cause, "2 consecutive states missed");
  EXPECT_TRUE(s.first(Kind::LegFault)->begins_containment);
  EXPECT_EQ(s.first(Kind::LegFault)->since_tick, -1);  // no injection announced
}

TEST(FaultDetectorMisses, AnAnswerBetweenMissesStartsTheCountAgain) {
  Script s(sim_config());
  s.begin();
  for (int i = 0; i < 20; ++i) s.sim_tick(i % 2 ? kLeg4 : 0);  // every other state missing
  EXPECT_EQ(s.det.faulty_mask(), 0);
  EXPECT_EQ(s.count(Kind::LegFault), 0);
}

TEST(FaultDetectorMisses, TheLimitIsTheConfiguredOne) {
  FaultDetectorConfig c = sim_config();
  c.miss_limit = 4;
  Script s(c);
  s.begin();
  s.sim_tick();
  for (int i = 0; i < 3; ++i) s.sim_tick(kLeg4);  // ticks 2..4
  EXPECT_EQ(s.det.faulty_mask(), 0);
  s.sim_tick(kLeg4);  // tick 5: the fourth
  EXPECT_EQ(s.fault_tick(4), 5);
  EXPECT_EQ(s.first(Kind::LegFault)->cause, "4 consecutive states missed");
}

TEST(FaultDetectorMisses, TheLatencyStartsAtTheAnnouncedInjection) {
  Script s(sim_config());
  s.begin();
  for (int i = 0; i < 4; ++i) s.sim_tick();
  s.det.injection(4, 123456789);  // EVENT FAULT_INJECTED in tick 5
  s.sim_tick(kLeg4);
  s.sim_tick(kLeg4);
  const FaultNotice* f = s.first(Kind::LegFault, 4);
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->tick, 6);
  EXPECT_EQ(f->since_tick, 5);
  EXPECT_EQ(f->since_utime, 123456789);
}

TEST(FaultDetectorMisses, ASilentFaultyLegIsLockedAndNotWaitedFor) {
  Script s(sim_config());
  s.begin();
  s.sim_tick();
  s.sim_tick(kLeg4);
  s.sim_tick(kLeg4);
  ASSERT_EQ(s.det.faulty_mask(), kLeg4);
  // tick 4: leg 4 silent again: not awaited, so the tick is complete with the other five
  s.answer_all(kLeg4);
  EXPECT_FALSE(s.det.awaited(4));
  EXPECT_TRUE(s.det.replies_complete());
  EXPECT_EQ(s.det.silent_faulty_mask(), kLeg4);  // its foot is locked in the next step
  // a late state of tick 3 is a setpoint too: not locked, and the faulty leg that answered is
  // waited for in lockstep
  const LegStateVerdict v = s.answer(4, 3);
  EXPECT_TRUE(v.update);
  EXPECT_FALSE(v.on_time);
  EXPECT_EQ(s.det.silent_faulty_mask(), 0);
  EXPECT_TRUE(s.det.awaited(4));
  EXPECT_FALSE(s.det.replies_complete());
}

TEST(FaultDetectorMisses, TheLockstepReplyTimeoutIsAFaultAtOnce) {
  Script s(sim_config());
  s.begin();
  s.sim_tick();
  s.answer_all(kLeg4 | 1);
  EXPECT_FALSE(s.det.replies_complete());
  s.det.reply_timeout("no state within 250 ms (lockstep)");
  s.collect();
  EXPECT_EQ(s.det.faulty_mask(), kLeg4 | 1);
  ASSERT_EQ(s.count(Kind::LegFault), 2);
  EXPECT_EQ(s.notices[0].leg, 1);
  EXPECT_TRUE(s.notices[0].begins_containment);
  EXPECT_EQ(s.notices[1].leg, 4);
  EXPECT_FALSE(s.notices[1].begins_containment);  // the containment has begun already
  EXPECT_EQ(s.notices[1].cause, "no state within 250 ms (lockstep)");
  EXPECT_TRUE(s.det.replies_complete());
}

// ---------------------------------------------------------------- grace for the N-th miss

TEST(FaultDetectorGrace, OnTheNthMissedStateComingWithinHalfATickIsLateNotAFault) {
  for (const bool on : {true, false}) {
    FaultDetectorConfig c = realtime_config();
    if (!on) c.miss_grace_ticks = 0.0;
    Script s(c);
    s.begin();
    s.rt_tick();
    s.rt_tick(kLeg4);  // tick 2 missed
    s.rt_tick(kLeg4);  // tick 3 missed: the N-th
    // tick 3's state of leg 4 comes after the boundary, before the grace ends (a descheduled
    // process), then its state of tick 4 on time
    s.answer(4, 3);
    s.rt_tick();
    for (int i = 0; i < 5; ++i) s.rt_tick();
    SCOPED_TRACE(on ? "grace on" : "grace off");
    if (on) {
      EXPECT_EQ(s.det.faulty_mask(), 0);
      EXPECT_EQ(s.det.stats().graced, 1);
      EXPECT_EQ(s.det.leg(4).missed, 0);  // on time again since tick 4
    } else {
      EXPECT_EQ(s.fault_tick(4), 3);  // at the boundary of the N-th miss
      EXPECT_EQ(s.det.stats().graced, 0);
    }
  }
}

TEST(FaultDetectorGrace, ADeadLegIsFaultyWhenTheGraceEnds) {
  Script s(realtime_config());
  s.begin();
  s.rt_tick();
  s.rt_tick(kLeg4);
  const int64_t boundary3 = s.now + s.period_us;
  s.rt_tick(kLeg4);  // the N-th miss at the boundary of tick 3: grace until 5 ms later
  EXPECT_EQ(s.det.faulty_mask(), 0);
  ASSERT_TRUE(s.det.next_deadline().has_value());
  EXPECT_EQ(*s.det.next_deadline(), boundary3 + 5000);
  s.now = boundary3 + 4999;
  s.poll();
  EXPECT_EQ(s.det.faulty_mask(), 0);
  s.now = boundary3 + 5000;
  s.poll();
  EXPECT_EQ(s.det.faulty_mask(), kLeg4);
  EXPECT_EQ(s.fault_tick(4), 4);  // detected in tick 4, within N+1 ticks of the kill
  EXPECT_EQ(s.first(Kind::LegFault)->cause, "2 consecutive states missed");
  EXPECT_FALSE(s.det.next_deadline().has_value());
}

TEST(FaultDetectorGrace, AStateOfAnOlderTickDoesNotEndTheGrace) {
  Script s(realtime_config());
  s.begin();
  s.rt_tick();
  s.rt_tick(kLeg4);
  s.rt_tick(kLeg4);
  s.now += 1000;
  s.answer(4, 2);  // tick 2's state, late: not the missing one of tick 3
  s.now += 4000;
  s.poll();
  EXPECT_EQ(s.det.faulty_mask(), kLeg4);
  EXPECT_EQ(s.det.stats().graced, 0);
}

TEST(FaultDetectorGrace, NoGraceWhereNothingMoreCanArrive) {
  Script s(realtime_config());  // even with the realtime allowances configured
  s.begin();
  s.sim_tick();
  s.sim_tick(kLeg4);
  s.sim_tick(kLeg4);
  EXPECT_EQ(s.fault_tick(4), 3);
  EXPECT_FALSE(s.det.next_deadline().has_value());
}

// ---------------------------------------------------------------- common mode

TEST(FaultDetectorCommonMode, OnTwoLegsLateTogetherFor50msAreAStallNotAFault) {
  for (const bool on : {true, false}) {
    FaultDetectorConfig c = realtime_config();
    if (!on) c.common_mode_excuse_s = 0.0;
    Script s(c);
    s.begin();
    s.rt_tick();
    for (int i = 0; i < 5; ++i) s.rt_tick(0b11);  // legs 1 and 2 late at 5 boundaries (ticks 2..6)
    for (int i = 0; i < 5; ++i) s.rt_tick();
    SCOPED_TRACE(on ? "common mode on" : "common mode off");
    if (on) {
      EXPECT_EQ(s.det.stats().late_leg_states, 10);
      EXPECT_EQ(s.det.stats().late_ticks, 5);
      EXPECT_EQ(s.det.faulty_mask(), 0);
      EXPECT_EQ(s.det.stats().common_mode_ticks, 5);
    } else {
      EXPECT_EQ(s.det.faulty_mask(), 0b11);
      EXPECT_EQ(s.fault_tick(1), 4);  // N-th miss at the boundary of tick 3, the grace ends in tick 4
      EXPECT_EQ(s.fault_tick(2), 4);
      EXPECT_EQ(s.det.stats().common_mode_ticks, 0);
      EXPECT_EQ(s.det.stats().late_leg_states, 4);  // faulty legs are not late
      EXPECT_EQ(s.det.stats().late_ticks, 2);
    }
  }
}

TEST(FaultDetectorCommonMode, AStallLongerThan100msIsAFault) {
  Script s(realtime_config());
  s.begin();
  s.rt_tick();
  for (int i = 0; i < 10; ++i) s.rt_tick(0b11);  // 10 boundaries = 100 ms: excused
  EXPECT_EQ(s.det.faulty_mask(), 0);
  EXPECT_EQ(s.det.stats().common_mode_ticks, 10);
  s.rt_tick(0b11);  // 110 ms: the first miss that counts
  EXPECT_EQ(s.det.faulty_mask(), 0);
  EXPECT_EQ(s.det.leg(1).missed, 1);
  s.rt_tick(0b11);  // the second (tick 13), then its grace
  EXPECT_EQ(s.det.faulty_mask(), 0);
  s.rt_tick(0b11);
  EXPECT_EQ(s.det.faulty_mask(), 0b11);
  EXPECT_EQ(s.fault_tick(1), 14);
  EXPECT_EQ(s.det.stats().common_mode_ticks, 10);
}

TEST(FaultDetectorCommonMode, OneLateLegIsNotCommonMode) {
  Script s(realtime_config());
  s.begin();
  s.rt_tick();
  s.rt_tick(kLeg4);
  s.rt_tick(kLeg4);
  s.rt_tick(kLeg4);
  EXPECT_EQ(s.fault_tick(4), 4);
  EXPECT_EQ(s.det.stats().common_mode_ticks, 0);
}

TEST(FaultDetectorCommonMode, TheShareOfLateLegsIsConfigured) {
  FaultDetectorConfig c = realtime_config();
  c.common_mode_one_in = 2;  // now half of the healthy legs must be late: 2 of 6 is not
  Script s(c);
  s.begin();
  s.rt_tick();
  for (int i = 0; i < 3; ++i) s.rt_tick(0b11);
  EXPECT_EQ(s.det.faulty_mask(), 0b11);
  EXPECT_EQ(s.det.stats().common_mode_ticks, 0);
  Script t(c);
  t.begin();
  t.rt_tick();
  for (int i = 0; i < 3; ++i) t.rt_tick(0b111);  // 3 of 6: half
  EXPECT_EQ(t.det.faulty_mask(), 0);
  EXPECT_EQ(t.det.stats().common_mode_ticks, 3);
}

// ---------------------------------------------------------------- a LEG_COMMAND sent late

TEST(FaultDetectorShortTick, OnLateStatesOfTicksWhoseCommandWentOutLateAreNotMisses) {
  for (const bool on : {true, false}) {
    FaultDetectorConfig c = realtime_config();
    if (!on) c.short_tick_fraction = 0.0;
    Script s(c);
    s.begin();
    s.rt_tick(0, 2000);  // the command of tick 2 goes out 2 ms late: 8 ms to answer
    s.rt_tick(kLeg4, 2000);
    s.rt_tick(kLeg4, 2000);
    s.rt_tick(kLeg4, 2000);
    s.rt_tick();
    s.rt_tick();
    SCOPED_TRACE(on ? "short ticks on" : "short ticks off");
    if (on) {
      EXPECT_EQ(s.det.faulty_mask(), 0);
      EXPECT_EQ(s.det.stats().short_ticks, 3);
      EXPECT_EQ(s.det.stats().late_leg_states, 3);  // counted, not missed
    } else {
      EXPECT_EQ(s.fault_tick(4), 4);  // misses at ticks 2 and 3, the grace ends in tick 4
      EXPECT_EQ(s.det.stats().short_ticks, 0);
      EXPECT_EQ(s.det.stats().late_leg_states, 2);
    }
  }
}

TEST(FaultDetectorShortTick, MissesOfFullTicksStillCount) {
  Script s(realtime_config());
  s.begin();
  s.rt_tick(0, 500);  // 9.5 ms to answer: a full tick (>= 90 %)
  s.rt_tick(kLeg4, 500);
  s.rt_tick(kLeg4, 500);
  s.rt_tick(kLeg4);  // still silent when the grace of the second miss ends
  EXPECT_EQ(s.fault_tick(4), 4);
  EXPECT_EQ(s.det.stats().short_ticks, 0);
}

// ---------------------------------------------------------------- heartbeat

TEST(FaultDetectorHeartbeat, ALegHeardOnceThenSilentFor350msIsFaulty) {
  Script s(realtime_config());
  s.begin();
  s.det.heartbeat(2, 4242, s.now);
  s.det.heartbeat(5, 4343, s.now);
  const int64_t t0 = s.now;
  s.now = t0 + 300000;
  s.det.heartbeat(5, 4343, s.now);  // leg 5 keeps beating
  s.now = t0 + 350000;
  s.poll();
  EXPECT_EQ(s.det.faulty_mask(), 0);
  s.now = t0 + 350001;
  s.poll();
  EXPECT_EQ(s.det.faulty_mask(), 1 << 1);
  ASSERT_EQ(s.count(Kind::LegFault), 1);
  EXPECT_EQ(s.first(Kind::LegFault)->cause, "no HEARTBEAT for 350 ms");
  EXPECT_EQ(s.det.leg(2).pid, 4242);
  // legs never heard (1, 3, 4, 6) are not faulty by their heartbeat
  s.now = t0 + 10000000;
  s.poll();
  EXPECT_EQ(s.det.faulty_mask(), (1 << 1) | (1 << 4));
}

// ---------------------------------------------------------------- invalid states

TEST(FaultDetectorInvalid, TheCheckOfALegState) {
  std::string why;
  EXPECT_TRUE(check_leg_state(3, state(3, 5), 5, 4, &why).has_value());
  auto bad = [&](LegStateSample s, int64_t tick = 5, int64_t last = 4) {
    why.clear();
    EXPECT_FALSE(check_leg_state(3, s, tick, last, &why).has_value());
    return why;
  };
  LegStateSample s = state(3, 5);
  s.foot_earth.y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(bad(s), "non-finite position or joint value");
  s = state(3, 5);
  s.joints.theta = std::numeric_limits<double>::infinity();
  EXPECT_EQ(bad(s), "non-finite position or joint value");
  s = state(3, 5);
  s.leg = 4;
  EXPECT_EQ(bad(s), "leg 4 on LEG_STATE_3");
  s.leg = 9;
  EXPECT_EQ(bad(s), "leg 9 is not 1..6");
  s = state(3, 5);
  s.sub_phase = 4;
  EXPECT_EQ(bad(s), "sub_phase 4 is not 0..3");
  EXPECT_EQ(bad(state(3, 6)), "tick 6 is ahead of the supervisor's 5");
  EXPECT_EQ(bad(state(3, 3)), "tick 3 is older than its last state's 4");
  // joints beyond the limits by more than 1 mm: invalid unless the leg reports its limit
  s = state(3, 5);
  s.joints.d1 = joint_limits(3).d1.max + 2e-3;
  EXPECT_NE(bad(s).find("joints beyond the mechanical limits (d1 "), std::string::npos);
  s.reports_joint_limit = true;
  EXPECT_TRUE(check_leg_state(3, s, 5, 4, &why).has_value());
  s.reports_joint_limit = false;
  s.joints.d1 = joint_limits(3).d1.max + 0.5e-3;  // within the 1 mm tolerance
  EXPECT_TRUE(check_leg_state(3, s, 5, 4, &why).has_value());
}

TEST(FaultDetectorInvalid, ATickEndingWithOnlyAnInvalidStateIsAFaultAtOnce) {
  Script s(sim_config());
  s.begin();
  s.sim_tick();
  LegStateSample g = state(6, s.k);
  g.foot_body.z() = std::numeric_limits<double>::quiet_NaN();  // garbled
  const LegStateVerdict v = s.send(6, g);
  EXPECT_TRUE(v.rejected);
  EXPECT_FALSE(v.update);
  EXPECT_FALSE(v.on_time);
  // judged at the tick's end: a valid state of the tick could still come
  EXPECT_EQ(s.det.faulty_mask(), 0);
  s.answer_all(1 << 5);
  EXPECT_FALSE(s.det.replies_complete());
  s.det.boundary();
  s.collect();
  EXPECT_EQ(s.det.faulty_mask(), 1 << 5);
  EXPECT_EQ(s.fault_tick(6), 2);  // within the tick: detected within 1 tick
  EXPECT_EQ(s.count(Kind::LegFault), 1);
  EXPECT_EQ(s.first(Kind::LegFault)->cause, "invalid state: non-finite position or joint value");
  EXPECT_FALSE(s.det.leg(6).in);
}

TEST(FaultDetectorInvalid, AnInvalidCopyDoesNotFaultALegWhoseValidStateComesInTime) {
  Script s(sim_config());
  s.begin();
  s.sim_tick();
  // before the real state: a NaN copy, and a copy its receiver refused by content
  LegStateSample g = state(2, s.k);
  g.foot_earth.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(s.send(2, g).rejected);
  s.det.invalid_state(2, s.k, "leg 5 on LEG_STATE_2");
  EXPECT_TRUE(s.answer(2, s.k).on_time);
  // after it: another NaN copy
  EXPECT_TRUE(s.send(2, g).rejected);
  s.sim_tick();
  // a state for another tick than the current one neither completes nor faults
  LegStateSample late = state(4, s.k - 5);
  late.foot_earth.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(s.send(4, late).rejected);
  s.det.invalid_state(4, s.k + 7, "tick ahead");
  s.sim_tick();
  for (int i = 0; i < 5; ++i) s.sim_tick();
  EXPECT_EQ(s.det.faulty_mask(), 0);
  EXPECT_EQ(s.count(Kind::LegFault), 0);
}

TEST(FaultDetectorInvalid, OnlyInvalidStatesAtTheRealtimeBoundaryOrTheReplyTimeout) {
  Script rt(realtime_config());
  rt.begin();
  rt.rt_tick();
  LegStateSample g = state(3, rt.k);
  g.joints.d1 = std::numeric_limits<double>::quiet_NaN();
  rt.send(3, g);
  rt.rt_tick(1 << 2);  // the boundary with only the invalid state of leg 3: faulty at once
  EXPECT_EQ(rt.det.faulty_mask(), 1 << 2);
  EXPECT_EQ(rt.fault_tick(3), 2);
  Script ls(sim_config());
  ls.begin();
  ls.sim_tick();
  ls.det.invalid_state(1, ls.k, "t is not tick x dt");
  ls.answer_all(1 << 0);
  ls.det.reply_timeout("no state within 250 ms (lockstep)");
  ls.collect();
  ASSERT_EQ(ls.count(Kind::LegFault, 1), 1);
  EXPECT_EQ(ls.first(Kind::LegFault, 1)->cause, "invalid state: t is not tick x dt");
}

TEST(FaultDetectorInvalid, BeforeTheFirstTickAnInvalidStateIsOnlyRejected) {
  Script s(sim_config());
  LegStateSample g = state(2, 0);
  g.leg = 3;
  EXPECT_TRUE(s.send(2, g).rejected);
  EXPECT_EQ(s.det.faulty_mask(), 0);
  EXPECT_EQ(s.count(Kind::LegFault), 0);
}

TEST(FaultDetectorInvalid, JointLimitReportedByTheLegIsAWarningNotAFault) {
  Script s(sim_config());
  s.begin();
  LegStateSample w = state(1, 1);
  w.joints.d2 = joint_limits(1).d2.min - 0.05;
  w.reports_joint_limit = true;
  EXPECT_TRUE(s.send(1, w).on_time);
  EXPECT_TRUE(s.det.leg(1).warn_joint_limit);
  EXPECT_EQ(s.det.faulty_mask(), 0);
}

TEST(FaultDetectorInvalid, StaleAndDuplicateStates) {
  Script s(sim_config());
  s.begin();
  s.sim_tick();  // tick 1 in; now tick 2
  EXPECT_TRUE(s.answer(2, 2).on_time);
  const LegStateVerdict dup = s.answer(2, 2);
  EXPECT_FALSE(dup.update);
  EXPECT_FALSE(dup.on_time);
  EXPECT_FALSE(dup.rejected);
  // a late state of tick 1 after tick 2's: older than the supervisor's copy: refused (a replay),
  // not a fault: the leg's own state of the tick came
  EXPECT_TRUE(s.answer(2, 1).rejected);
  s.sim_tick();
  EXPECT_EQ(s.det.faulty_mask(), 0);
}

// ---------------------------------------------------------------- the leg reports itself faulty

TEST(FaultDetectorModeFaulty, ALegReportingItselfFaultyIsFaultyAtOnce) {
  Script s(sim_config());
  s.begin();
  for (int i = 0; i < 3; ++i) s.sim_tick();
  ASSERT_EQ(s.k, 4);
  const LegStateVerdict v = s.answer(5, 4, SubPhase::Support, true);
  // its state is still where its foot is: used, and the tick is answered
  EXPECT_FALSE(v.rejected);
  EXPECT_TRUE(v.update);
  EXPECT_TRUE(v.on_time);
  EXPECT_EQ(s.det.faulty_mask(), 1 << 4);
  ASSERT_EQ(s.count(Kind::LegFault), 1);
  EXPECT_EQ(s.fault_tick(5), 4);
  EXPECT_EQ(s.first(Kind::LegFault)->cause, "the leg reports itself faulty (mode FAULTY)");
  EXPECT_TRUE(s.det.awaited(5));  // it answers: lockstep waits for it
}

TEST(FaultDetectorModeFaulty, OnlyStatesNotReportingFaultyCountTowardsRecovery) {
  Script s(sim_config());  // dt 0.01: 10 good states
  s.begin();
  s.sim_tick();
  s.answer(5, s.k, SubPhase::Support, true);
  s.sim_tick(1 << 4);
  for (int i = 0; i < 30; ++i) {
    s.answer(5, s.k, SubPhase::Support, true);
    s.sim_tick(1 << 4, 0.0);
  }
  EXPECT_EQ(s.det.faulty_mask(), 1 << 4);
  EXPECT_EQ(s.det.leg(5).good, 0);
  EXPECT_EQ(s.count(Kind::LegFault), 1);  // one fault, not one per state
  for (int i = 0; i < 9; ++i) s.sim_tick(0, 0.0);
  EXPECT_EQ(s.det.faulty_mask(), 1 << 4);
  EXPECT_EQ(s.det.leg(5).good, 9);
  s.sim_tick(0, 0.0);
  EXPECT_EQ(s.det.faulty_mask(), 0);
  EXPECT_EQ(s.count(Kind::LegRecovered, 5), 1);
}

TEST(FaultDetectorModeFaulty, ALateStateReportingFaultyIsAFaultToo) {
  Script s(sim_config());
  s.begin();
  s.sim_tick();
  s.sim_tick(1 << 2);  // leg 3 misses tick 2
  const LegStateVerdict v = s.answer(3, 2, SubPhase::Support, true);
  EXPECT_TRUE(v.update);
  EXPECT_FALSE(v.on_time);
  EXPECT_EQ(s.fault_tick(3), 3);
}

// ---------------------------------------------------------------- recovery

TEST(FaultDetectorRecovery, ValidOnTimeStatesInSupportFor100ms) {
  Script s(sim_config());
  s.begin();
  s.sim_tick();
  s.sim_tick(kLeg4);
  s.sim_tick(kLeg4);
  ASSERT_EQ(s.det.faulty_mask(), kLeg4);
  for (int i = 0; i < 5; ++i) s.sim_tick(0, 0.0);  // 5 good
  s.sim_tick(kLeg4, 0.0);                          // a miss: the count starts again
  EXPECT_EQ(s.det.leg(4).good, 0);
  for (int i = 0; i < 5; ++i) s.sim_tick(0, 0.0);
  s.answer(4, s.k, SubPhase::Transfer);  // not in support: starts again
  s.sim_tick(kLeg4, 0.0);
  EXPECT_EQ(s.det.leg(4).good, 0);
  for (int i = 0; i < 9; ++i) s.sim_tick(0, 0.0);
  EXPECT_EQ(s.det.faulty_mask(), kLeg4);
  LegStateSample g = state(4, s.k);
  g.target.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(s.send(4, g).rejected);  // an invalid state: starts again (at the tick's end), no second fault
  s.sim_tick(kLeg4, 0.0);
  EXPECT_EQ(s.det.leg(4).good, 0);
  EXPECT_EQ(s.count(Kind::LegFault), 1);
  for (int i = 0; i < 9; ++i) s.sim_tick(0, 0.0);
  EXPECT_EQ(s.det.faulty_mask(), kLeg4);
  const int64_t k_ready = s.k;
  s.det.restart(4, 555);
  s.sim_tick(0, 0.0);  // the 10th in a row
  EXPECT_EQ(s.det.faulty_mask(), 0);
  const FaultNotice* r = s.first(Kind::LegRecovered, 4);
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->tick, k_ready);
  EXPECT_EQ(r->fault_tick, 3);
  EXPECT_EQ(r->since_tick, k_ready);
  EXPECT_EQ(r->since_utime, 555);
  // the last faulty leg: every leg ready; the vehicle stood already (safe stop)
  const FaultNotice* all = s.first(Kind::EveryLegReady);
  ASSERT_NE(all, nullptr);
  EXPECT_TRUE(all->standing);
  EXPECT_TRUE(s.det.resume_pending());
}

TEST(FaultDetectorRecovery, TheRecoveryTimeFollowsTheTick) {
  FaultDetectorConfig c = sim_config();
  c.dt = 0.05;  // 100 ms is 2 ticks
  Script s(c);
  s.begin();
  s.sim_tick();
  s.sim_tick(kLeg4);
  s.sim_tick(kLeg4);
  s.sim_tick();
  EXPECT_EQ(s.det.faulty_mask(), kLeg4);
  s.sim_tick();
  EXPECT_EQ(s.det.faulty_mask(), 0);
  c.dt = 0.2;  // 100 ms is half a tick: at least 2 ticks
  Script t(c);
  t.begin();
  t.sim_tick();
  t.sim_tick(kLeg4);
  t.sim_tick(kLeg4);
  t.sim_tick();
  EXPECT_EQ(t.det.faulty_mask(), kLeg4);
  t.sim_tick();
  EXPECT_EQ(t.det.faulty_mask(), 0);
}

// ---------------------------------------------------------------- safe stop and resume

TEST(FaultDetectorSafeStop, WhenTheBodyStandsOnEveryHealthyLeg) {
  Script s(sim_config());
  s.begin();
  s.sim_tick();
  s.sim_tick(kLeg4);
  s.sim_tick(kLeg4);  // fault in tick 3
  ASSERT_EQ(s.det.faulty_mask(), kLeg4);
  EXPECT_TRUE(s.det.containment());
  EXPECT_TRUE(s.det.refuses_motion());
  s.answer_all(kLeg4);
  s.det.tick_processed(rates(2e-3), 0x3f);       // still moving
  s.det.tick_processed(rates(5e-4), 0x3f & ~1);  // standing, but leg 1 (healthy) in the air
  s.collect();
  EXPECT_EQ(s.count(Kind::SafeStop), 0);
  s.det.tick_processed(rates(5e-4), 0x3f & ~kLeg4);  // the faulty leg's foot does not matter
  s.collect();
  ASSERT_EQ(s.count(Kind::SafeStop), 1);
  EXPECT_EQ(s.first(Kind::SafeStop)->since_tick, 3);
  EXPECT_EQ(s.first(Kind::SafeStop)->tick, 4);
  EXPECT_TRUE(s.det.safe_stop());
  s.det.tick_processed(rates(0.0), 0x3f);  // once per containment
  s.collect();
  EXPECT_EQ(s.count(Kind::SafeStop), 1);
  // standing, but a leg is still faulty: motion is refused; once it recovered it resumes walking
  EXPECT_TRUE(s.det.refuses_motion());
  s.det.boundary();
  s.begin();
  for (int i = 0; i < 10; ++i) s.sim_tick(0, 0.0);
  EXPECT_EQ(s.det.faulty_mask(), 0);
  EXPECT_FALSE(s.det.refuses_motion());
  EXPECT_EQ(s.count(Kind::WalkingResumed), 0);  // waits for a motion command
  s.det.motion_command("DRIVER_COMMAND from 'test' #3");
  s.collect();
  ASSERT_EQ(s.count(Kind::WalkingResumed), 1);
  EXPECT_EQ(s.notices.back().cause, "DRIVER_COMMAND from 'test' #3");
  EXPECT_EQ(s.notices.back().since_tick, 3);
  EXPECT_FALSE(s.det.containment());
  EXPECT_FALSE(s.det.resume_pending());
  s.det.motion_command("again");
  s.collect();
  EXPECT_EQ(s.count(Kind::WalkingResumed), 1);
}

TEST(FaultDetectorSafeStop, BeforeTheSafeStopMotionIsRefusedEvenWithEveryLegReady) {
  FaultDetectorConfig c = sim_config();
  c.dt = 0.05;
  Script s(c);
  s.begin();
  s.sim_tick();
  s.sim_tick(kLeg4);
  s.sim_tick(kLeg4);
  s.sim_tick(0, 0.5);
  s.sim_tick(0, 0.5);  // recovered while the body still moves
  EXPECT_EQ(s.det.faulty_mask(), 0);
  ASSERT_NE(s.first(Kind::EveryLegReady), nullptr);
  EXPECT_FALSE(s.first(Kind::EveryLegReady)->standing);
  EXPECT_TRUE(s.det.refuses_motion());
  s.sim_tick(0, 0.0);
  EXPECT_EQ(s.count(Kind::SafeStop), 1);
  EXPECT_FALSE(s.det.refuses_motion());
  EXPECT_EQ(s.count(Kind::WalkingResumed), 0);
}

TEST(FaultDetectorSafeStop, AutoResumeAtTheRecoveryOrAtTheSafeStopWhicheverComesLast) {
  FaultDetectorConfig c = sim_config();
  c.dt = 0.05;
  c.auto_resume = true;
  {  // the safe stop first, then the recovery
    Script s(c);
    s.begin();
    s.sim_tick();
    s.sim_tick(kLeg4);
    s.sim_tick(kLeg4, 0.0);  // fault, and the body stands
    EXPECT_EQ(s.count(Kind::SafeStop), 1);
    s.sim_tick(0, 0.0);
    s.sim_tick(0, 0.0);
    ASSERT_EQ(s.notices.size(), 4u);
    EXPECT_EQ(s.notices[2].kind, Kind::LegRecovered);
    EXPECT_EQ(s.notices[3].kind, Kind::WalkingResumed);
    EXPECT_EQ(s.notices[3].cause, "--auto-resume");
    EXPECT_EQ(s.count(Kind::EveryLegReady), 0);
  }
  {  // the recovery first, then the safe stop
    Script s(c);
    s.begin();
    s.sim_tick();
    s.sim_tick(kLeg4);
    s.sim_tick(kLeg4);
    s.sim_tick(0);
    s.sim_tick(0);
    EXPECT_EQ(s.count(Kind::EveryLegReady), 1);
    EXPECT_EQ(s.count(Kind::WalkingResumed), 0);
    s.sim_tick(0, 0.0);
    ASSERT_GE(s.notices.size(), 2u);
    EXPECT_EQ(s.notices[s.notices.size() - 2].kind, Kind::SafeStop);
    EXPECT_EQ(s.notices.back().kind, Kind::WalkingResumed);
    EXPECT_EQ(s.notices.back().since_tick, 3);
  }
}

TEST(FaultDetectorSafeStop, ANewFaultBeforeTheResumeKeepsTheContainment) {
  FaultDetectorConfig c = sim_config();
  c.dt = 0.05;
  Script s(c);
  s.begin();
  s.sim_tick();
  s.sim_tick(kLeg4);
  s.sim_tick(kLeg4, 0.0);
  s.sim_tick(0, 0.0);
  s.sim_tick(0, 0.0);
  EXPECT_TRUE(s.det.resume_pending());
  s.sim_tick(1);
  s.sim_tick(1);  // leg 1 faulty now
  EXPECT_EQ(s.det.faulty_mask(), 1);
  EXPECT_FALSE(s.det.resume_pending());
  EXPECT_FALSE(s.first(Kind::LegFault, 1)->begins_containment);
  EXPECT_EQ(s.det.fault_start_tick(), 3);
  EXPECT_TRUE(s.det.refuses_motion());
}

TEST(FaultDetectorSafeStop, WithoutContainmentItDetectsAndKeepsWalking) {
  FaultDetectorConfig c = sim_config();
  c.containment = false;
  Script s(c);
  s.begin();
  s.sim_tick();
  s.sim_tick(kLeg4);
  s.sim_tick(kLeg4, 0.0);
  EXPECT_EQ(s.det.faulty_mask(), kLeg4);
  EXPECT_FALSE(s.first(Kind::LegFault)->begins_containment);
  EXPECT_FALSE(s.det.containment());
  EXPECT_FALSE(s.det.refuses_motion());
  for (int i = 0; i < 20; ++i) s.sim_tick(0, 0.0);
  EXPECT_EQ(s.det.faulty_mask(), 0);
  EXPECT_EQ(s.count(Kind::SafeStop), 0);
  EXPECT_EQ(s.count(Kind::EveryLegReady), 0);
  EXPECT_EQ(s.det.fault_start_tick(), -1);
}

TEST(FaultDetectorConfigCheck, ImpossibleValuesAreRefusedByName) {
  FaultDetectorConfig c;
  c.miss_grace_ticks = 1.5;
  try {
    FaultDetector d(c);
    FAIL() << "accepted miss_grace_ticks 1.5";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("miss_grace_ticks"), std::string::npos);
  }
  c = FaultDetectorConfig{};
  c.miss_limit = 0;
  EXPECT_THROW(FaultDetector{c}, std::invalid_argument);
  c = FaultDetectorConfig{};
  c.dt = 0.0;
  EXPECT_THROW(FaultDetector{c}, std::invalid_argument);
}

}  // namespace
}  // namespace asv
