// Tests for zmp_limit.{hpp,cpp} and the walk cycle's hook (walk_zmp.cpp): worked cases of |a| <= g spare / h, which
// law limits when, the vertical and rotation rates untouched, bad input; and in the walking loop with the dynamics
// model: the defaults change nothing, and the ZMP laws keep the model's ZMP margin positive where the listing's
// deceleration and rate filters lose it (docs/dynamics.md "A ZMP-aware deceleration").
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <vector>

#include "asv/dynamics.hpp"
#include "asv/rigid_tree.hpp"
#include "asv/walk_cycle.hpp"
#include "asv/zmp_limit.hpp"

namespace asv {
namespace {

constexpr double kG = thesis::kGravity;

// A square support of half-width 1 m about the origin: the origin's margin is 1 m.
ZmpLimitInput square_case() {
  ZmpLimitInput in;
  in.dt = 0.01;
  in.cg = Eigen::Vector2d::Zero();
  in.cg_height = 1.6;
  in.feet = {{1, 1}, {-1, 1}, {-1, -1}, {1, -1}};
  in.prev_earth_velocity = Vec3(1.0, 0.0, 0.0);
  in.rates.trans = Vec3(0.9, 0.0, 0.02);  // -10 m/s^2 along x in one tick of 0.01 s
  in.rates.rot = Vec3(0.01, -0.02, 0.3);
  in.slowed = true;
  return in;
}

ZmpLaw law(DecelLaw d, StabilityCheck s, double margin_min = 0.05) {
  ZmpLaw z;
  z.decel_law = d, z.stability = s, z.margin_min = margin_min;
  return z;
}

TEST(ZmpLimit, DefaultsAreTheListingsAndInactive) {
  const ZmpLaw z;
  EXPECT_EQ(z.decel_law, DecelLaw::Factors);
  EXPECT_EQ(z.stability, StabilityCheck::Static);
  EXPECT_EQ(z.margin_min, 0.05);
  EXPECT_FALSE(z.active());
  EXPECT_STREQ(to_string(DecelLaw::Zmp), "zmp");
  EXPECT_STREQ(to_string(StabilityCheck::Static), "static");
}

TEST(ZmpLimit, PointMassZmpMovesAgainstTheAcceleration) {
  const Eigen::Vector2d p = point_mass_zmp({0.5, -0.2}, {-2.0, 1.0}, 1.6, kG);
  EXPECT_NEAR(p.x(), 0.5 + 1.6 * 2.0 / kG, 1e-15);
  EXPECT_NEAR(p.y(), -0.2 - 1.6 / kG, 1e-15);
}

TEST(ZmpLimit, WorkedCaseDecelerationLimitedToTheSpareMargin) {
  const ZmpLimitResult r = zmp_limit(law(DecelLaw::Zmp, StabilityCheck::Static), square_case());
  // m0 = 1 m, spare = 0.95 m, |a| <= g 0.95 / 1.6 = 5.8227 m/s^2
  EXPECT_NEAR(r.static_margin, 1.0, 1e-12);
  EXPECT_NEAR(r.spare, 0.95, 1e-12);
  EXPECT_NEAR(r.accel_limit, kG * 0.95 / 1.6, 1e-12);
  EXPECT_NEAR(r.accel, 10.0, 1e-9);
  // planned: the ZMP 1.6 * 10 / g = 1.632 m ahead, 0.632 m outside the square
  EXPECT_NEAR(r.planned_margin, 1.0 - 16.0 / kG, 1e-9);
  EXPECT_TRUE(r.limited);
  EXPECT_FALSE(r.unstable);                                             // the stability check is the static one
  EXPECT_NEAR(r.rates.trans.x(), 1.0 - 0.01 * kG * 0.95 / 1.6, 1e-12);  // 0.94177 m/s
  EXPECT_NEAR(r.rates.trans.y(), 0.0, 1e-15);
  EXPECT_EQ(r.rates.trans.z(), 0.02);  // the regulated axes and the rotation keep their laws
  EXPECT_EQ(r.rates.rot, square_case().rates.rot);
  EXPECT_NEAR(r.margin, 0.05, 1e-9);  // exactly zmp_margin_min
}

TEST(ZmpLimit, DecelLawActsOnlyWhenDecelerateSlows) {
  ZmpLimitInput in = square_case();
  in.slowed = false;  // a rate filter's step, not decelerate.c
  const ZmpLimitResult r = zmp_limit(law(DecelLaw::Zmp, StabilityCheck::Static), in);
  EXPECT_FALSE(r.limited);
  EXPECT_FALSE(r.unstable);
  EXPECT_EQ(r.rates.trans, in.rates.trans);
  // the zmp stability check catches it: flagged and limited the same way
  const ZmpLimitResult s = zmp_limit(law(DecelLaw::Factors, StabilityCheck::Zmp), in);
  EXPECT_TRUE(s.unstable);
  EXPECT_TRUE(s.limited);
  EXPECT_NEAR(s.rates.trans.x(), 1.0 - 0.01 * kG * 0.95 / 1.6, 1e-12);
  EXPECT_NEAR(s.margin, 0.05, 1e-9);
}

TEST(ZmpLimit, WithinTheLimitNothingChanges) {
  ZmpLimitInput in = square_case();
  in.rates.trans.x() = 0.97;  // 3 m/s^2: the ZMP 0.49 m ahead, margin 0.51 m
  for (const ZmpLaw& z : {law(DecelLaw::Zmp, StabilityCheck::Zmp), law(DecelLaw::Zmp, StabilityCheck::Static)}) {
    const ZmpLimitResult r = zmp_limit(z, in);
    EXPECT_FALSE(r.limited);
    EXPECT_FALSE(r.unstable);
    EXPECT_EQ(r.rates.trans, in.rates.trans);
    EXPECT_NEAR(r.margin, 1.0 - 1.6 * 3.0 / kG, 1e-9);
  }
}

TEST(ZmpLimit, NoSpareMarginKeepsTheLastVelocity) {
  ZmpLimitInput in = square_case();
  in.cg = Eigen::Vector2d(0.97, 0.0);  // 3 cm from the front edge: less than zmp_margin_min
  const ZmpLimitResult r = zmp_limit(law(DecelLaw::Zmp, StabilityCheck::Zmp), in);
  EXPECT_NEAR(r.static_margin, 0.03, 1e-12);
  EXPECT_EQ(r.spare, 0.0);
  EXPECT_EQ(r.accel_limit, 0.0);
  EXPECT_TRUE(r.unstable);
  EXPECT_TRUE(r.limited);
  EXPECT_NEAR(r.rates.trans.x(), 1.0, 1e-15);  // no acceleration at all this tick
  EXPECT_NEAR(r.margin, 0.03, 1e-12);
}

TEST(ZmpLimit, EarthFrameWithTheBodyTurned) {
  ZmpLimitInput in = square_case();
  in.rotation = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()).toRotationMatrix();  // body x along earth y
  in.prev_earth_velocity = Vec3(0.0, 1.0, 0.0);
  const ZmpLimitResult r = zmp_limit(law(DecelLaw::Zmp, StabilityCheck::Static), in);
  EXPECT_NEAR(r.accel, 10.0, 1e-9);
  EXPECT_NEAR(r.rates.trans.x(), 1.0 - 0.01 * kG * 0.95 / 1.6, 1e-12);
  EXPECT_NEAR(r.rates.trans.y(), 0.0, 1e-12);
  // a turn at constant body rates accelerates the body centre (the velocity turns): that counts
  ZmpLimitInput turn = square_case();
  turn.rates.trans = Vec3(1.0, 0.0, 0.0);
  turn.rotation = Eigen::AngleAxisd(0.02, Vec3::UnitZ()).toRotationMatrix();
  const ZmpLimitResult t = zmp_limit(law(DecelLaw::Factors, StabilityCheck::Zmp), turn);
  EXPECT_NEAR(t.accel, 2.0 * std::sin(0.01) / 0.01, 1e-9);  // |R v - v| / dt
  EXPECT_FALSE(t.limited);
}

TEST(ZmpLimit, RejectsBadInput) {
  const ZmpLaw z = law(DecelLaw::Zmp, StabilityCheck::Zmp);
  ZmpLimitInput in = square_case();
  in.dt = 0.0;
  EXPECT_THROW(zmp_limit(z, in), std::invalid_argument);
  in = square_case();
  in.cg_height = 0.0;
  EXPECT_THROW(zmp_limit(z, in), std::invalid_argument);
  in = square_case();
  EXPECT_THROW(zmp_limit(law(DecelLaw::Zmp, StabilityCheck::Zmp, -0.01), in), std::invalid_argument);
}

TEST(ZmpLimit, ModelCentreOfMassBelowTheBodyCentre) {
  const double z = model_cg_offset_z();
  std::printf("the model's centre of mass standing: %.4f m below the body centre, h = %.4f m\n", -z, thesis::kH0 + z);
  EXPECT_LT(z, -0.3);
  EXPECT_GT(z, -0.5);
  // with every joint at zero (the feet 0.35 m higher) it lies a few centimetres higher
  const RigidTree t = asv_tree();
  TreeConfig q;
  q.joints = Eigen::VectorXd::Zero(t.joint_count());
  EXPECT_NEAR(t.center_of_mass(q).z(), z, 0.1);
}

// The walking loop (WalkSupervisor and six LegControllers, as asv_sim without the nodes) with the dynamics model.
struct Walk {
  WalkSupervisor sup;
  std::vector<LegController> legs;
  DynamicsModel model;
  explicit Walk(const WalkConfig& c, Gait g) : sup(c, g) {
    for (int leg = 1; leg <= kNumLegs; ++leg) legs.emplace_back(leg);
  }
  // one tick: the supervisor's tick and the model's estimate of it
  std::pair<SupervisorTick, DynamicsEstimate> step(const DriverInput& in) {
    const SupervisorTick tk = sup.step(in);
    DynamicsInput d;
    d.dt = sup.config().dt, d.reset = tk.reset, d.pose = tk.pose, d.rates = tk.rates;
    for (int leg = 1; leg <= kNumLegs; ++leg) {
      const LegTickResult r = legs[leg - 1].step(leg_tick_command(tk, sup, leg));
      sup.update_leg(leg, r.state, tk.tick);
      d.foot_earth[leg - 1] = r.state.foot_earth;
      d.support[leg - 1] = r.state.sub == SubPhase::Support;
    }
    return {tk, model.step(d)};
  }
};

struct RunFigures {
  double min_zmp_margin = 1e300, t_min = 0.0, distance = 0.0;
  double min_decel_margin = 1e300, t_decel = 0.0;  // over the ticks decelerate.c slowed
  int decel_ticks = 0, limited_ticks = 0, unstable_ticks = 0, cwv_ticks = 0;
};

DriverInput motion(Gait g, double a, double b = 0.0) {
  DriverInput d;
  d.kind = DriverInput::Kind::Motion;
  d.gait = g;
  if (g == Gait::Wave) d.vx = a, d.vy = b;
  if (g != Gait::Wave) d.speed = a, d.heading = b;
  return d;
}

// `first` until t_stop, then `then` (default: a stop); the model's smallest ZMP margins
RunFigures run(const ZmpLaw& z, Gait g, const DriverInput& first, double t_stop, double duration,
               std::optional<DriverInput> then = std::nullopt) {
  WalkConfig c;
  c.zmp = z;
  Walk w(c, g);
  DriverInput stop;
  stop.kind = DriverInput::Kind::Stop;
  stop.gait = g;
  RunFigures f;
  const int n = static_cast<int>(std::lround(duration / c.dt));
  for (int k = 1; k <= n; ++k) {
    const double t0 = (k - 1) * c.dt;
    const auto [tk, e] = w.step(t0 < t_stop ? first : then.value_or(stop));
    if (e.ground.zmp_margin < f.min_zmp_margin) f.min_zmp_margin = e.ground.zmp_margin, f.t_min = k * c.dt;
    if (tk.warn_decel && e.ground.zmp_margin < f.min_decel_margin)
      f.min_decel_margin = e.ground.zmp_margin, f.t_decel = k * c.dt;
    f.decel_ticks += tk.warn_decel, f.limited_ticks += tk.zmp.limited, f.unstable_ticks += tk.zmp.unstable;
    f.cwv_ticks += tk.warn_cwv;
    f.distance = tk.pose.position.head<2>().norm();
  }
  std::printf(
      "  min ZMP margin %.4f m at %.2f s (decelerating: %.4f m at %.2f s), decelerated %d, limited %d, unstable %d, "
      "outside CWV %d, %.3f m walked\n",
      f.min_zmp_margin, f.t_min, f.min_decel_margin, f.t_decel, f.decel_ticks, f.limited_ticks, f.unstable_ticks,
      f.cwv_ticks, f.distance);
  return f;
}

TEST(ZmpLimit, DefaultLawLeavesTheWalkAsItWas) {
  // with the defaults the hook does not run; with zmp_margin_min changed alone neither
  WalkConfig a, b;
  b.zmp.margin_min = 0.2;
  Walk wa(a, Gait::Wave), wb(b, Gait::Wave);
  for (int k = 1; k <= 300; ++k) {
    const DriverInput in = motion(Gait::Wave, k < 200 ? 1.0 : 0.0);
    const SupervisorTick ta = wa.step(in).first, tb = wb.step(in).first;
    ASSERT_EQ(ta.rates.trans, tb.rates.trans) << k;
    ASSERT_EQ(ta.pose.position, tb.pose.position) << k;
    ASSERT_FALSE(tb.zmp.limited);
  }
}

// The mission's sidestep (wave vx 0.5 m/s for 15 s, then vy 0.3 m/s): the period falls below min_period and
// decelerate.c's factor 0.7 on vy brakes at up to 8.6 m/s^2; the model's ZMP leaves the support by 0.3 m. With
// decel_law "zmp" the same trigger brakes within the ZMP's spare margin and the ZMP stays inside.
TEST(ZmpLimit, ZmpDecelerationKeepsTheMarginWhereTheFactorsLoseIt) {
  std::printf("wave vx 0.5 m/s, vy 0.3 m/s from 15 s: factors\n");
  const RunFigures fa = run(ZmpLaw{}, Gait::Wave, motion(Gait::Wave, 0.5), 15.0, 20.0, motion(Gait::Wave, 0.0, 0.3));
  std::printf("decel_law zmp\n");
  const RunFigures fz = run(law(DecelLaw::Zmp, StabilityCheck::Static), Gait::Wave, motion(Gait::Wave, 0.5), 15.0, 20.0,
                            motion(Gait::Wave, 0.0, 0.3));
  EXPECT_LT(fa.min_decel_margin, -0.25);  // the listing's: -0.315 m at 16.54 s
  EXPECT_GT(fa.decel_ticks, 0);
  EXPECT_GT(fz.min_decel_margin, 0.0);
  EXPECT_GT(fz.min_zmp_margin, 0.0);
  EXPECT_GT(fz.limited_ticks, 0);
  EXPECT_GT(fz.min_zmp_margin - fa.min_zmp_margin, 0.25);
  EXPECT_EQ(fz.cwv_ticks, 0);  // braking more gently does not run a foot out of its working volume
  RecordProperty("factors_min_zmp_margin", std::to_string(fa.min_zmp_margin));
  RecordProperty("zmp_min_zmp_margin", std::to_string(fz.min_zmp_margin));
  // FTL at 1 m/s, then a stop: the factors' -8.1 m/s^2 at the stop; decel_law "zmp" keeps the decelerated ticks
  // inside (the lateral steps of FTL's steering are not deceleration: stability "zmp" is for those, below)
  const RunFigures ga = run(ZmpLaw{}, Gait::Ftl, motion(Gait::Ftl, 1.0), 12.0, 16.0);
  const RunFigures gz = run(law(DecelLaw::Zmp, StabilityCheck::Static), Gait::Ftl, motion(Gait::Ftl, 1.0), 12.0, 16.0);
  EXPECT_LT(ga.min_decel_margin, 0.0);
  EXPECT_GT(gz.min_decel_margin, 0.0);
}

// The wave gait at 1 m/s, then a stop: the rate filter's step (-1 m/s / tau2 = -4 m/s^2) is not decelerate.c's,
// so decel_law "zmp" does not see it; stability "zmp" limits it.
TEST(ZmpLimit, ZmpStabilityKeepsTheMarginAtTheRateFiltersStep) {
  const DriverInput wave = motion(Gait::Wave, 1.0);
  std::printf("wave 1 m/s, stop at 12 s: factors, static\n");
  const RunFigures fa = run(ZmpLaw{}, Gait::Wave, wave, 12.0, 16.0);
  std::printf("stability zmp\n");
  const RunFigures fz = run(law(DecelLaw::Zmp, StabilityCheck::Zmp), Gait::Wave, wave, 12.0, 16.0);
  EXPECT_LT(fa.min_zmp_margin, 0.0);
  EXPECT_GT(fz.min_zmp_margin, 0.0);
  EXPECT_GT(fz.unstable_ticks, 0);
  EXPECT_EQ(fz.cwv_ticks, 0);
  // FTL at 1 m/s with both: the steering's lateral steps and the stop limited too
  const RunFigures gz = run(law(DecelLaw::Zmp, StabilityCheck::Zmp), Gait::Ftl, motion(Gait::Ftl, 1.0), 12.0, 16.0);
  EXPECT_GT(gz.min_zmp_margin, 0.0);
  RecordProperty("factors_min_zmp_margin", std::to_string(fa.min_zmp_margin));
  RecordProperty("zmp_min_zmp_margin", std::to_string(fz.min_zmp_margin));
}

}  // namespace
}  // namespace asv
