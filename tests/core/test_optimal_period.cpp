// Tests for optimal_period.{hpp,cpp} (opt_period.c; docs/conventions.md "Optimal period": foot velocity
// -(v + w x r), tmin a running minimum over the supporting legs, a foot outside its volume sets
// tmin = 0.1, period = (tmin - 0.1)/(1 - phase/beta), the direction switch only below OUTER_LIMIT).
#include <gtest/gtest.h>

#include <cmath>

#include "asv/optimal_period.hpp"

namespace asv {
namespace {

constexpr double kLong = 1000000.0;  // LONG_TIME

struct Case {
  PerLeg<double> phase{};
  PerLeg<Vec3> foot{};
  PerLeg<SubPhase> sub{};
  PerLeg<WorkingVolume> cwv = working_volumes(WorkingVolumeMode::Constrained);
  Case() {
    for (int i = 0; i < kNumLegs; ++i) {
      sub[i] = SubPhase::Transfer;  // not supporting unless a test says so
      foot[i] = cwv[i].center();
      phase[i] = 0.7;
    }
  }
  void support(int leg, double ph, const Vec3& p) {
    sub[leg - 1] = SubPhase::Support;
    phase[leg - 1] = ph;
    foot[leg - 1] = p;
  }
};

BodyRates vx(double v) {
  BodyRates r;
  r.trans.x() = v;
  return r;
}

TEST(OptimalPeriod, OneFootAtCentrePhaseZero) {
  // leg 1 foot at its CWV centre (1.55, 0.95, -1.60), vx = 0.5: foot velocity (-0.5, 0, 0);
  // tmin = (1.55 - 0.95)/0.5 = 1.2 s; phase 0: period = (1.2 - 0.1)/(1 - 0) = 1.1 s
  Case c;
  c.support(1, 0.0, c.cwv[0].center());
  const OptimalPeriod op = optimal_period(c.phase, c.foot, c.sub, vx(0.5), c.cwv, WaveDirection::Forward);
  EXPECT_NEAR(op.tmin, 1.2, 1e-12);
  EXPECT_NEAR(op.period, 1.1, 1e-12);
  EXPECT_EQ(op.direction, WaveDirection::Forward);
}

TEST(OptimalPeriod, HalfTheSupportDone) {
  // phase 0.25 = half of beta: fs_phase = 0.5, period = (1.2 - 0.1)/(1 - 0.5) = 2.2 s
  Case c;
  c.support(1, 0.25, c.cwv[0].center());
  const OptimalPeriod op = optimal_period(c.phase, c.foot, c.sub, vx(0.5), c.cwv, WaveDirection::Forward);
  EXPECT_NEAR(op.tmin, 1.2, 1e-12);
  EXPECT_NEAR(op.period, 2.2, 1e-12);
}

TEST(OptimalPeriod, FootOutsideItsVolume) {
  // leg 3 foot at x = 0.7 > 0.60 (outside): tmin = 0.1 -> period (0.1 - 0.1)/1 = 0
  Case c;
  c.support(3, 0.0, Vec3(0.7, 0.95, -1.60));
  const OptimalPeriod op = optimal_period(c.phase, c.foot, c.sub, vx(0.5), c.cwv, WaveDirection::Forward);
  EXPECT_EQ(op.tmin, 0.1);
  EXPECT_EQ(op.period, 0.0);
  // a foot outside is ignored while it is not supporting
  c.sub[2] = SubPhase::Transfer;
  const OptimalPeriod none = optimal_period(c.phase, c.foot, c.sub, vx(0.5), c.cwv, WaveDirection::Forward);
  EXPECT_EQ(none.period, kLong);
}

TEST(OptimalPeriod, RunningMinimumOverLegs) {
  // leg 1 at centre, phase 0: tmin 1.2, period 1.1
  // leg 3 at x = -0.30 (0.30 from its x.min -0.60), phase 0: own tmin 0.30/0.5 = 0.6 -> period 0.5
  // min over legs: 0.5; tmin = 0.6
  Case c;
  c.support(1, 0.0, c.cwv[0].center());
  c.support(3, 0.0, Vec3(-0.30, 0.95, -1.60));
  const OptimalPeriod op = optimal_period(c.phase, c.foot, c.sub, vx(0.5), c.cwv, WaveDirection::Forward);
  EXPECT_NEAR(op.tmin, 0.6, 1e-12);
  EXPECT_NEAR(op.period, 0.5, 1e-12);
  // The listing's tmin is a RUNNING minimum (L2716): a later leg's period uses min(tmin so far, own).
  // leg 1 at centre phase 0.25 (own: tmin 1.2 -> 2.2), leg 4 at centre phase 0 with tmin 1.2 too
  // -> (1.2 - 0.1)/1 = 1.1; minimum 1.1.
  Case d;
  d.support(1, 0.25, d.cwv[0].center());
  d.support(4, 0.0, d.cwv[3].center());
  EXPECT_NEAR(optimal_period(d.phase, d.foot, d.sub, vx(0.5), d.cwv, WaveDirection::Forward).period, 1.1, 1e-12);
  // Order effect of the running minimum: leg 1 (x = 1.25, own tmin 0.30/0.5 = 0.6, phase 0.25)
  // before leg 3 (centre, own tmin 0.6/0.5 = 1.2, phase 0). Leg 1: (0.6 - 0.1)/(1 - 0.5) = 1.0.
  // Leg 3 uses the running tmin 0.6: (0.6 - 0.1)/1 = 0.5 (with its own tmin it would be 1.1).
  // Period 0.5 (a per-leg minimum would give 1.0).
  Case e;
  e.support(1, 0.25, Vec3(1.25, 0.95, -1.60));
  e.support(3, 0.0, e.cwv[2].center());
  EXPECT_NEAR(optimal_period(e.phase, e.foot, e.sub, vx(0.5), e.cwv, WaveDirection::Forward).period, 0.5, 1e-12);
  // the same two legs the other way round (leg 1 at centre phase 0, leg 3 at x = -0.30 phase 0.25):
  // leg 1: 1.1/1 = 1.1; leg 3: running tmin 0.6 -> 0.5/0.5 = 1.0 -> period 1.0
  Case g;
  g.support(1, 0.0, g.cwv[0].center());
  g.support(3, 0.25, Vec3(-0.30, 0.95, -1.60));
  EXPECT_NEAR(optimal_period(g.phase, g.foot, g.sub, vx(0.5), g.cwv, WaveDirection::Forward).period, 1.0, 1e-12);
  // a foot outside in an earlier leg forces tmin 0.1 for all later legs too: period 0
  Case f;
  f.support(1, 0.0, Vec3(2.5, 0.95, -1.60));  // x > 2.15
  f.support(3, 0.0, f.cwv[2].center());
  const OptimalPeriod of = optimal_period(f.phase, f.foot, f.sub, vx(0.5), f.cwv, WaveDirection::Forward);
  EXPECT_EQ(of.tmin, 0.1);
  EXPECT_EQ(of.period, 0.0);
}

TEST(OptimalPeriod, TminBelowMarginGivesNegativeForwardPeriod) {
  // The listing formula as printed: a supporting foot inside its volume but less than 0.1 s from
  // its boundary gives tmin < 0.1 and a NEGATIVE forward period. Leg 1 at x = 0.97 (0.02 m from
  // x.min), vx 0.5: tmin = 0.02/0.5 = 0.04, period = (0.04 - 0.1)/1 = -0.06, direction Forward.
  // (See test_deceleration.cpp, ForwardNegativePeriodDoesNotReverseThePhase.)
  Case c;
  c.support(1, 0.0, Vec3(0.97, 0.95, -1.60));
  const OptimalPeriod op = optimal_period(c.phase, c.foot, c.sub, vx(0.5), c.cwv, WaveDirection::Forward);
  EXPECT_NEAR(op.tmin, 0.04, 1e-12);
  EXPECT_NEAR(op.period, -0.06, 1e-12);
  EXPECT_EQ(op.direction, WaveDirection::Forward);
}

TEST(OptimalPeriod, NoSupportingLegsIsLongTime) {
  Case c;
  const OptimalPeriod op = optimal_period(c.phase, c.foot, c.sub, vx(0.5), c.cwv, WaveDirection::Forward);
  EXPECT_EQ(op.period, kLong);
  EXPECT_EQ(op.tmin, kLong);
}

TEST(OptimalPeriod, AtRestIsNearlyLongTime) {
  // all six feet at their centres, supporting, phase 0, at rest: tmin = LONG_TIME,
  // period = (1e6 - 0.1)/1
  Case c;
  for (int leg = 1; leg <= 6; ++leg) c.support(leg, 0.0, c.cwv[leg - 1].center());
  const OptimalPeriod op = optimal_period(c.phase, c.foot, c.sub, BodyRates{}, c.cwv, WaveDirection::Forward);
  EXPECT_EQ(op.tmin, kLong);
  EXPECT_NEAR(op.period, kLong - 0.1, 1e-6);
}

TEST(OptimalPeriod, DirectionChoiceAtLowSpeed) {
  // leg 1 at its centre, phase 0.25 (fs_phase = 0.5, bs_phase = (0.5 - 0.25)/0.5 = 0.5)
  Case c;
  c.support(1, 0.25, c.cwv[0].center());
  // vx = 0.05 (> INNER 0.0152, speed < OUTER 0.0608): Forward even when Backward before;
  // tmin = 0.6/0.05 = 12 s, period = (12 - 0.1)/(1 - 0.5) = 23.8 s
  OptimalPeriod op = optimal_period(c.phase, c.foot, c.sub, vx(0.05), c.cwv, WaveDirection::Backward);
  EXPECT_EQ(op.direction, WaveDirection::Forward);
  EXPECT_NEAR(op.tmin, 12.0, 1e-9);
  EXPECT_NEAR(op.period, 23.8, 1e-9);
  // vx = -0.05: Backward; foot moves +x, tmin = (2.15 - 1.55)/0.05 = 12 s,
  // bs_period = (12 - 0.1)/(1 - 0.5) = 23.8; the phases then run with signed_period = -23.8
  op = optimal_period(c.phase, c.foot, c.sub, vx(-0.05), c.cwv, WaveDirection::Forward);
  EXPECT_EQ(op.direction, WaveDirection::Backward);
  EXPECT_NEAR(op.period, 23.8, 1e-9);
  EXPECT_NEAR(signed_period(op.period, op.direction), -23.8, 1e-9);
  // backward at phase 0.1: bs_phase = 0.4/0.5 = 0.8, period = 11.9/(1 - 0.8) = 59.5
  Case b;
  b.support(1, 0.1, b.cwv[0].center());
  op = optimal_period(b.phase, b.foot, b.sub, vx(-0.05), b.cwv, WaveDirection::Forward);
  EXPECT_NEAR(op.period, 59.5, 1e-9);
  // ... and forward at phase 0.1: fs_phase 0.2, period = 11.9/0.8 = 14.875
  op = optimal_period(b.phase, b.foot, b.sub, vx(0.05), b.cwv, WaveDirection::Backward);
  EXPECT_NEAR(op.period, 14.875, 1e-9);
  // |vx| below INNER_LIMIT: no change of direction in either sense
  op = optimal_period(c.phase, c.foot, c.sub, vx(0.01), c.cwv, WaveDirection::Backward);
  EXPECT_EQ(op.direction, WaveDirection::Backward);
  EXPECT_LT(signed_period(op.period, op.direction), 0.0);
  op = optimal_period(c.phase, c.foot, c.sub, vx(-0.01), c.cwv, WaveDirection::Forward);
  EXPECT_EQ(op.direction, WaveDirection::Forward);
  EXPECT_GT(op.period, 0.0);
}

TEST(OptimalPeriod, NoDirectionChangeAtHigherSpeed) {
  // vx = -0.5 (speed 0.5 > OUTER_LIMIT) while Forward: stays Forward;
  // foot velocity +0.5: tmin = (2.15 - 1.55)/0.5 = 1.2, fs_period = 1.1/(1 - 0.5) = 2.2
  Case c;
  c.support(1, 0.25, c.cwv[0].center());
  OptimalPeriod op = optimal_period(c.phase, c.foot, c.sub, vx(-0.5), c.cwv, WaveDirection::Forward);
  EXPECT_EQ(op.direction, WaveDirection::Forward);
  EXPECT_NEAR(op.period, 2.2, 1e-12);
  // vx = +0.5 while Backward: stays Backward, period 1.1/(1 - 0.5) = 2.2, run backwards
  op = optimal_period(c.phase, c.foot, c.sub, vx(0.5), c.cwv, WaveDirection::Backward);
  EXPECT_EQ(op.direction, WaveDirection::Backward);
  EXPECT_NEAR(op.period, 2.2, 1e-12);
  // slow in x but fast sideways (speed = hypot(0.05, 0.06) = 0.078 > OUTER_LIMIT): no switch
  BodyRates r = vx(0.05);
  r.trans.y() = 0.06;
  op = optimal_period(c.phase, c.foot, c.sub, r, c.cwv, WaveDirection::Backward);
  EXPECT_EQ(op.direction, WaveDirection::Backward);
}

TEST(OptimalPeriod, SupportFootVelocityWithRotation) {
  // v = (0.5, 0, 0), w = (0, 0, 0.2), r = leg 1 centre (1.55, 0.95, -1.60):
  // w x r = (0*(-1.6) - 0.2*0.95, 0.2*1.55 - 0*(-1.6), 0*0.95 - 0*1.55) = (-0.19, 0.31, 0)
  // foot velocity = -(v + w x r) = -(0.31, 0.31, 0)
  BodyRates r;
  r.trans = Vec3(0.5, 0.0, 0.0);
  r.rot = Vec3(0.0, 0.0, 0.2);
  const Vec3 p(1.55, 0.95, -1.60);
  const Vec3 v = support_foot_velocity(r, p);
  EXPECT_NEAR(v.x(), -0.31, 1e-15);
  EXPECT_NEAR(v.y(), -0.31, 1e-15);
  EXPECT_NEAR(v.z(), 0.0, 1e-15);
  // roll rate: w = (0.1, 0, 0): w x r = (0, 0.1*1.6, 0.1*0.95) = (0, 0.16, 0.095) -> -(0, 0.16, 0.095)
  BodyRates q;
  q.rot = Vec3(0.1, 0.0, 0.0);
  const Vec3 u = support_foot_velocity(q, p);
  EXPECT_NEAR(u.x(), 0.0, 1e-15);
  EXPECT_NEAR(u.y(), -0.16, 1e-15);
  EXPECT_NEAR(u.z(), -0.095, 1e-15);
  // time to leave: x: (1.55 - 0.95)/0.31 = 1.93548, y: (0.95 - 0.60)/0.31 = 1.12903 -> 1.12903
  const WorkingVolume v1 = constrained_working_volume(1);
  EXPECT_NEAR(time_to_leave(v1, p, v), 0.35 / 0.31, 1e-12);
  // through optimal_period: phase 0 -> (0.35/0.31 - 0.1)/1
  Case c;
  c.support(1, 0.0, p);
  EXPECT_NEAR(optimal_period(c.phase, c.foot, c.sub, r, c.cwv, WaveDirection::Forward).period, 0.35 / 0.31 - 0.1,
              1e-12);
}

TEST(OptimalPeriod, TimeToLeave) {
  const WorkingVolume v = constrained_working_volume(1);  // x 0.95..2.15, y 0.60..1.31, z -2.40..-0.80
  const Vec3 c = v.center();
  EXPECT_EQ(time_to_leave(v, c, Vec3::Zero()), kLong);
  EXPECT_NEAR(time_to_leave(v, c, Vec3(-0.5, 0, 0)), 1.2, 1e-12);  // (1.55 - 0.95)/0.5
  EXPECT_NEAR(time_to_leave(v, c, Vec3(0.3, 0, 0)), 2.0, 1e-12);   // (2.15 - 1.55)/0.3
  EXPECT_NEAR(time_to_leave(v, c, Vec3(0, 0.1, 0)), 3.6, 1e-12);   // (1.31 - 0.95)/0.1
  EXPECT_NEAR(time_to_leave(v, c, Vec3(0, -0.1, 0)), 3.5, 1e-12);  // (0.95 - 0.60)/0.1
  EXPECT_NEAR(time_to_leave(v, c, Vec3(0, 0, 0.4)), 2.0, 1e-12);   // (-0.80 + 1.60)/0.4
  EXPECT_NEAR(time_to_leave(v, c, Vec3(0, 0, -0.4)), 2.0, 1e-12);  // (-1.60 + 2.40)/0.4
  // the minimum over the axes
  EXPECT_NEAR(time_to_leave(v, c, Vec3(-0.5, 0.1, 0.4)), 1.2, 1e-12);
  // on the boundary moving out: 0 (x.min is 95 * 0.01 = 0.9500000000000001, hence NEAR)
  EXPECT_NEAR(time_to_leave(v, Vec3(0.95, 0.95, -1.6), Vec3(-0.1, 0, 0)), 0.0, 1e-12);
  // the boundary itself, exactly
  EXPECT_EQ(time_to_leave(v, Vec3(v.x.min, 0.95, -1.6), Vec3(-0.1, 0, 0)), 0.0);
  // already beyond the face it moves toward: negative (callers check contains() first)
  EXPECT_LT(time_to_leave(v, Vec3(0.90, 0.95, -1.6), Vec3(-0.1, 0, 0)), 0.0);
}

}  // namespace
}  // namespace asv
