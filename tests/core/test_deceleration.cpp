// Tests for deceleration.{hpp,cpp} (decelerate.c; docs/conventions.md "Constants": listing factors x 0.95, y 0.7,
// z 0.95, wx 0.95, wy 0.95, wz 0.7 per 0.01 s tick, the prose's 0.9 / 0.8 as an option;
// min_period a parameter, default 0.8 s). Factors scale as factor^(dt/0.01).
#include <gtest/gtest.h>

#include <cmath>

#include "asv/deceleration.hpp"
#include "asv/leg_phase.hpp"
#include "asv/optimal_period.hpp"

namespace asv {
namespace {

BodyRates sample_rates() {
  BodyRates r;
  r.trans = Vec3(1.0, 0.5, -0.2);
  r.rot = Vec3(0.1, -0.3, 0.4);
  return r;
}

TEST(Deceleration, FactorTables) {
  const auto& l = decel_factors(DecelFactors::Listing);
  const std::array<double, 6> listing = {0.95, 0.7, 0.95, 0.95, 0.95, 0.7};
  EXPECT_EQ(l, listing);
  const auto& t = decel_factors(DecelFactors::Text);
  EXPECT_EQ(t[0], 0.9);  // -10 % longitudinal
  EXPECT_EQ(t[1], 0.8);  // -20 % lateral
  EXPECT_EQ(t[5], 0.8);  // -20 % yaw
  EXPECT_EQ(thesis::kDefaultMinPeriod, 0.8);
}

TEST(Deceleration, BelowMinPeriodSlowsWithListingFactors) {
  // period 0.5 < 0.8: slowed, period raised to 0.8, each axis times its factor (dt = 0.01 exactly)
  const BodyRates r = sample_rates();
  const Deceleration d = decelerate(r, 0.5, 0.8, decel_factors(DecelFactors::Listing), 0.01);
  EXPECT_TRUE(d.slowed);
  EXPECT_EQ(d.period, 0.8);
  EXPECT_NEAR(d.rates.trans.x(), 1.0 * 0.95, 1e-15);
  EXPECT_NEAR(d.rates.trans.y(), 0.5 * 0.7, 1e-15);
  EXPECT_NEAR(d.rates.trans.z(), -0.2 * 0.95, 1e-15);
  EXPECT_NEAR(d.rates.rot.x(), 0.1 * 0.95, 1e-15);
  EXPECT_NEAR(d.rates.rot.y(), -0.3 * 0.95, 1e-15);
  EXPECT_NEAR(d.rates.rot.z(), 0.4 * 0.7, 1e-15);
  // period 0 (a foot outside its volume): slowed as well
  EXPECT_TRUE(decelerate(r, 0.0, 0.8, decel_factors(DecelFactors::Listing), 0.01).slowed);
}

TEST(Deceleration, TextFactors) {
  const BodyRates r = sample_rates();
  const Deceleration d = decelerate(r, 0.3, 0.8, decel_factors(DecelFactors::Text), 0.01);
  EXPECT_TRUE(d.slowed);
  EXPECT_NEAR(d.rates.trans.x(), 0.9, 1e-15);        // 1.0 * 0.9
  EXPECT_NEAR(d.rates.trans.y(), 0.5 * 0.8, 1e-15);  // 0.4
  EXPECT_NEAR(d.rates.rot.z(), 0.4 * 0.8, 1e-15);    // 0.32
  EXPECT_NEAR(d.rates.trans.z(), -0.2 * 0.95, 1e-15);
}

TEST(Deceleration, HalfTickAppliedTwiceEqualsOneTick) {
  // dt = 0.005: factor^(0.5) per call; two calls = factor^1
  const auto& f = decel_factors(DecelFactors::Listing);
  const BodyRates r = sample_rates();
  const Deceleration once = decelerate(r, 0.5, 0.8, f, 0.01);
  const Deceleration a = decelerate(r, 0.5, 0.8, f, 0.005);
  EXPECT_NEAR(a.rates.trans.x(), std::sqrt(0.95), 1e-15);
  EXPECT_NEAR(a.rates.trans.y(), 0.5 * std::sqrt(0.7), 1e-15);
  const Deceleration b = decelerate(a.rates, 0.5, 0.8, f, 0.005);
  EXPECT_LT((b.rates.trans - once.rates.trans).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((b.rates.rot - once.rates.rot).cwiseAbs().maxCoeff(), 1e-15);
  // dt = 0.02: factor^2
  const Deceleration dbl = decelerate(r, 0.5, 0.8, f, 0.02);
  EXPECT_NEAR(dbl.rates.trans.x(), 0.95 * 0.95, 1e-15);
  EXPECT_NEAR(dbl.rates.rot.z(), 0.4 * 0.7 * 0.7, 1e-15);
}

TEST(Deceleration, NegativePeriodIsTooShort) {
  // opt_period.c gives a negative period when a supporting foot is within 0.1 s of its boundary:
  // decelerate.c (listing) compares the signed value: slowed, period = +min_period. The backward
  // direction's sign is applied afterwards (signed_period), so it never reaches here.
  const BodyRates r = sample_rates();
  for (double p : {-0.5, -2.0, -1e6}) {
    const Deceleration d = decelerate(r, p, 0.8, decel_factors(DecelFactors::Listing), 0.01);
    EXPECT_TRUE(d.slowed) << p;
    EXPECT_EQ(d.period, 0.8) << p;
    EXPECT_NEAR(d.rates.trans.x(), 0.95, 1e-15);
  }
  EXPECT_EQ(signed_period(0.8, WaveDirection::Backward), -0.8);
  EXPECT_EQ(signed_period(0.8, WaveDirection::Forward), 0.8);
}

// Regression: the forward formula of opt_period.c is negative when tmin < 0.1; the legs must not
// then run backwards (observed once in a 10 s FTL walk at 0.5 m/s heading 0.2).
TEST(Deceleration, ForwardNegativePeriodDoesNotReverseThePhase) {
  auto cwv = working_volumes(WorkingVolumeMode::Constrained);
  PerLeg<double> phase{};
  PerLeg<Vec3> foot{};
  PerLeg<SubPhase> sub{};
  for (int i = 0; i < kNumLegs; ++i) {
    sub[i] = SubPhase::Transfer;
    foot[i] = cwv[i].center();
    phase[i] = 0.7;
  }
  sub[0] = SubPhase::Support;
  phase[0] = 0.0;
  foot[0] = Vec3(0.97, 0.95, -1.60);  // tmin 0.04 s at vx 0.5
  BodyRates r;
  r.trans.x() = 0.5;
  const OptimalPeriod op = optimal_period(phase, foot, sub, r, cwv, WaveDirection::Forward);
  ASSERT_EQ(op.direction, WaveDirection::Forward);
  const Deceleration d = decelerate(r, op.period, 0.8, decel_factors(DecelFactors::Listing), 0.01);
  EXPECT_TRUE(d.slowed);
  EXPECT_EQ(d.period, 0.8);                                 // actual: -0.8
  EXPECT_GT(advance_body_phase(0.1, 0.01, d.period), 0.1);  // actual: 0.0875 (phase runs backwards)
}

TEST(Deceleration, AboveMinPeriodUnchanged) {
  const BodyRates r = sample_rates();
  for (double p : {0.8, 0.81, 2.2, 1000000.0}) {
    const Deceleration d = decelerate(r, p, 0.8, decel_factors(DecelFactors::Listing), 0.01);
    EXPECT_FALSE(d.slowed) << p;
    EXPECT_EQ(d.period, p);
    EXPECT_EQ(d.rates.trans, r.trans);
    EXPECT_EQ(d.rates.rot, r.rot);
  }
  // a different min_period parameter
  EXPECT_TRUE(decelerate(r, 1.0, 1.5, decel_factors(DecelFactors::Listing), 0.01).slowed);
  EXPECT_EQ(decelerate(r, 1.0, 1.5, decel_factors(DecelFactors::Listing), 0.01).period, 1.5);
}

TEST(Deceleration, RepeatedSlowingConverges) {
  // 100 ticks of slowing at dt 0.01: vx * 0.95^100, vy * 0.7^100
  BodyRates r = sample_rates();
  for (int k = 0; k < 100; ++k) r = decelerate(r, 0.5, 0.8, decel_factors(DecelFactors::Listing), 0.01).rates;
  EXPECT_NEAR(r.trans.x(), std::pow(0.95, 100), 1e-14);
  EXPECT_NEAR(r.trans.y(), 0.5 * std::pow(0.7, 100), 1e-14);
}

}  // namespace
}  // namespace asv
