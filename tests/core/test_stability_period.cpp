// Tests for stability_period.{hpp,cpp}: the stability period law on worked cases (the planar carry of
// a ground point, the period set by the volume, the bound, the rise limit, deceleration when no period
// from min_period up will do, the backward direction) and in the walking loop, against the listing's
// law at vx 0.5, vy 0.2 m/s (docs/findings.md: the listing's law loses static stability there).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "asv/foothold_selection.hpp"
#include "asv/optimal_period.hpp"
#include "asv/stability_period.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {
namespace {

constexpr double kPi = 3.14159265358979323846;

BodyRates rates(double vx, double vy = 0.0, double wz = 0.0) {
  BodyRates r;
  r.trans = Vec3(vx, vy, 0.0);
  r.rot = Vec3(0.0, 0.0, wz);
  return r;
}

// Tripod (1,4,5) in support at `phase`, feet at their volume centres; tripod (2,3,6) in the air at
// phase + 0.5, landing on the wave gait's touchdown point.
PerLeg<PeriodLawLeg> tripod(double phase, const BodyRates& r, const PerLeg<WorkingVolume>& cwv) {
  PerLeg<PeriodLawLeg> legs;
  for (int i = 0; i < kNumLegs; ++i) {
    const bool a = i == 0 || i == 3 || i == 4;
    legs[i].supporting = a;
    legs[i].phase = a ? phase : phase + 0.5;
    legs[i].foot = cwv[i].center();
    legs[i].target = wave_touchdown_body(cwv[i], r);
    legs[i].target_body_fixed = true;
  }
  return legs;
}

TEST(StabilityPeriod, CarriedPointStraightAndTurning) {
  // straight: a ground point 1 m ahead passes under the body at 0.5 m/s in 2 s
  const Vec3 p = carried_point(Vec3(1.0, 0.9, -1.6), rates(0.5), 2.0);
  EXPECT_NEAR(p.x(), 0.0, 1e-12);
  EXPECT_NEAR(p.y(), 0.9, 1e-12);
  EXPECT_NEAR(p.z(), -1.6, 1e-12);
  // turning on the spot at 0.5 rad/s: a point at (1, 0) is seen at (0, -1) after pi s
  const Vec3 q = carried_point(Vec3(1.0, 0.0, 0.0), rates(0.0, 0.0, 0.5), kPi);
  EXPECT_NEAR(q.x(), 0.0, 1e-12);
  EXPECT_NEAR(q.y(), -1.0, 1e-12);
  // a turn of radius 2 m about (0, 2): the centre of rotation stays put
  const Vec3 c = carried_point(Vec3(0.0, 2.0, 0.0), rates(1.0, 0.0, 0.5), 1.7);
  EXPECT_NEAR(c.x(), 0.0, 1e-12);
  EXPECT_NEAR(c.y(), 2.0, 1e-12);
}

TEST(StabilityPeriod, VolumeSetsThePeriodAtOneMetrePerSecond) {
  // vx 1 m/s, the supporting tripod at the start of its support with the feet at the volume centres:
  // a foot may travel 0.60 - 0.01 m before it is within the 0.01 m clearance of x_min, in beta T, so
  // T = 0.59 / (0.5 * 1.0) = 1.18 s. The static margin stays above 0.05 m (its smallest, 0.143 m,
  // at the end of the support, to the edge from leg 1 to leg 4), so the volume decides.
  const auto cwv = working_volumes(WorkingVolumeMode::Constrained);
  const BodyRates r = rates(1.0);
  const auto legs = tripod(0.0, r, cwv);
  const StabilityPeriodResult p = stability_period(legs, r, cwv, WaveDirection::Forward, 1e6, 0.8, 0.01);
  EXPECT_TRUE(p.feasible);
  EXPECT_NEAR(p.period, 1.18, 0.004);  // bisection on [0.8, 4] s, 10 steps: 3.1 ms
  EXPECT_LE(p.period, 1.18);
  EXPECT_GE(p.predicted_clearance, 0.01 - 1e-12);
  EXPECT_NEAR(p.predicted_clearance, 0.01, 0.002);
  EXPECT_GT(p.predicted_margin, 0.05);
  // a period 2 % longer would break the clearance
  const LookAhead la = look_ahead(legs, r, cwv, p.period * 1.02, false, StabilityPeriodConfig{});
  EXPECT_LT(la.clearance, 0.01);
}

TEST(StabilityPeriod, BoundedWhereTheListingGrowsWithoutBound) {
  // the supporting tripod one tick before the end of its support, slow walking: the listing's law
  // divides by 1 - phase/beta = 0.002 and answers hundreds of seconds; this law is bounded by 4 s
  const auto cwv = working_volumes(WorkingVolumeMode::Constrained);
  const BodyRates r = rates(0.1);
  const auto legs = tripod(0.499, r, cwv);
  PerLeg<double> phase;
  PerLeg<Vec3> foot;
  PerLeg<SubPhase> sub;
  for (int i = 0; i < kNumLegs; ++i) {
    phase[i] = legs[i].phase;
    foot[i] = legs[i].foot;
    sub[i] = legs[i].supporting ? SubPhase::Support : SubPhase::Transfer;
  }
  const OptimalPeriod listing = optimal_period(phase, foot, sub, r, cwv, WaveDirection::Forward);
  EXPECT_GT(listing.period, 100.0);
  const StabilityPeriodResult p = stability_period(legs, r, cwv, WaveDirection::Forward, 1e6, 0.8, 0.01);
  EXPECT_DOUBLE_EQ(p.period, 4.0);
  EXPECT_TRUE(p.feasible);
}

TEST(StabilityPeriod, RiseLimitAndStandstill) {
  const auto cwv = working_volumes(WorkingVolumeMode::Constrained);
  const BodyRates r = rates(0.1);
  const auto legs = tripod(0.1, r, cwv);
  // from 1.0 s the period may rise by 1 + 0.01 / 0.5 per tick
  const StabilityPeriodResult p = stability_period(legs, r, cwv, WaveDirection::Forward, 1.0, 0.8, 0.01);
  EXPECT_DOUBLE_EQ(p.target_period, 4.0);
  EXPECT_NEAR(p.period, 1.02, 1e-12);
  // and may fall at once
  const StabilityPeriodResult f =
      stability_period(tripod(0.0, rates(1.0), cwv), rates(1.0), cwv, WaveDirection::Forward, 3.0, 0.8, 0.01);
  EXPECT_NEAR(f.period, 1.18, 0.004);
  // at rest: the standing period, the phases stop
  const StabilityPeriodResult s =
      stability_period(tripod(0.1, rates(0.0), cwv), rates(0.0), cwv, WaveDirection::Forward, 1.0, 0.8, 0.01);
  EXPECT_EQ(s.period, thesis::kLongTime);
}

TEST(StabilityPeriod, DeceleratesWhenNoPeriodWillDo) {
  // vx 2 m/s: even min_period 0.8 s carries a foot 0.8 m in its support, beyond the 0.59 m it has
  const auto cwv = working_volumes(WorkingVolumeMode::Constrained);
  const BodyRates r = rates(2.0);
  const StabilityPeriodResult p = stability_period(tripod(0.0, r, cwv), r, cwv, WaveDirection::Forward, 1.0, 0.8, 0.01);
  EXPECT_FALSE(p.feasible);
  EXPECT_LT(p.period, 0.8);  // decelerate.c slows the body
  EXPECT_LT(p.predicted_clearance, 0.01);
}

TEST(StabilityPeriod, BackwardDirectionRunsThePhasesBackwards) {
  // backward at 1 m/s: the support runs from phase beta down to 0; the same 1.18 s by symmetry
  const auto cwv = working_volumes(WorkingVolumeMode::Constrained);
  const BodyRates r = rates(-1.0);
  auto legs = tripod(0.5, r, cwv);
  for (int i = 0; i < kNumLegs; ++i)
    if (!legs[i].supporting) legs[i].phase = 0.0;  // half a cycle on: the start of its (backward) transfer
  const StabilityPeriodResult p = stability_period(legs, r, cwv, WaveDirection::Backward, 1e6, 0.8, 0.01);
  EXPECT_NEAR(p.period, 1.18, 0.004);
}

// The walking loop of test_walk_cycle.cpp (supervisor, six leg controllers, reports back).
struct Loop {
  WalkSupervisor sup;
  std::vector<LegController> legs;
  SupervisorTick last;
  explicit Loop(const WalkConfig& cfg, Gait g) : sup(cfg, g) {
    for (int leg = 1; leg <= kNumLegs; ++leg) legs.emplace_back(leg);
  }
  void step(const DriverInput& in) {
    last = sup.step(in);
    PerLeg<LegTickCommand> cmds;
    for (int leg = 1; leg <= kNumLegs; ++leg) cmds[leg - 1] = leg_tick_command(last, sup, leg);
    for (int leg = 1; leg <= kNumLegs; ++leg) sup.update_leg(leg, legs[leg - 1].step(cmds[leg - 1]).state, last.tick);
  }
};

struct WaveRun {
  double min_margin = 1e300, max_period = 0.0;
  int decel = 0, cwv = 0;
};

WaveRun wave_run(PeriodLaw law, double vx, double vy, double seconds) {
  WalkConfig cfg;
  cfg.period_law = law;
  Loop loop(cfg, Gait::Wave);
  DriverInput in;
  in.kind = DriverInput::Kind::Motion;
  in.gait = Gait::Wave;
  in.vx = vx, in.vy = vy;
  WaveRun w;
  const int n = static_cast<int>(seconds / cfg.dt);
  for (int k = 1; k <= n; ++k) {
    loop.step(in);
    if (k * cfg.dt < 5.0) continue;  // from rest to the commanded speed
    w.min_margin = std::min(w.min_margin, loop.sup.stability_margin());
    w.max_period = std::max(w.max_period, std::abs(loop.last.period));
    w.decel += loop.last.warn_decel ? 1 : 0;
    w.cwv += loop.last.warn_cwv ? 1 : 0;
  }
  return w;
}

TEST(StabilityPeriod, WaveGaitKeepsItsMarginWhereTheListingLosesIt) {
  // docs/findings.md: walking forward and sideways, the listing's law lets the static margin go negative
  // (vx 0.4, vy 0.2 m/s from rest: -0.012 m); the stability law keeps it above 0.05 m (0.134 m)
  const WaveRun listing = wave_run(PeriodLaw::Listing, 0.4, 0.2, 30.0);
  const WaveRun law = wave_run(PeriodLaw::Stability, 0.4, 0.2, 30.0);
  EXPECT_LT(listing.min_margin, 0.0);
  EXPECT_GE(law.min_margin, 0.05);
  EXPECT_GT(law.min_margin - listing.min_margin, 0.1);
  EXPECT_LE(law.max_period, 4.0);
  EXPECT_EQ(law.cwv, 0);
  EXPECT_LE(law.decel, listing.decel);
}

}  // namespace
}  // namespace asv
