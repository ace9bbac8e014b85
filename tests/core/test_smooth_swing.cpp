// Tests for the smooth swing (SwingProfile::Smooth in foot_trajectory.{hpp,cpp}; docs/dynamics.md "A smooth swing"):
// the same sub-phases, targets and footholds as the listing's path, but the foot leaves and meets the ground at rest,
// peaks at FOOTLIFTHEIGHT in mid-transfer and never jumps, also when it starts off its curve.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "asv/body_motion.hpp"
#include "asv/foot_trajectory.hpp"
#include "asv/foothold_selection.hpp"
#include "asv/leg_phase.hpp"

namespace asv {
namespace {

constexpr double kDt = 0.01;
constexpr double kPeriod = 2.0;  // transfer time (1 - beta) * 2 = 1 s = 100 ticks

FootTickInput input(int leg, Gait gait, SwingProfile swing) {
  FootTickInput in;
  in.gait = gait;
  Pose pose;  // (0, 0, 1.6), level
  in.h = homogeneous_transform(pose);
  in.invh = inverse_transform(in.h);
  in.rates.trans.x() = 0.5;  // feeds the wave touchdown point and the FTL front foothold only (the body stands)
  in.period = kPeriod;
  in.cwv = constrained_working_volume(leg);
  in.dt = kDt;
  in.swing = swing;
  return in;
}

FootState standing_at(const Vec3& p, const FootTickInput& in) {
  FootState s;
  s.sub = SubPhase::Support;
  s.foot_earth = s.foothold = s.target = p;
  s.old_foothold = p - Vec3(1.0, 0.0, 0.0);
  s.foot_body = transform_point(in.invh, p);
  return s;
}

// One cycle from phase 0 (support) through the transfer back to support.
std::vector<FootState> cycle(int leg, FootState s, FootTickInput in, double phase0 = 0.0, int n = 200) {
  std::vector<FootState> out;
  double phase = phase0;
  for (int k = 0; k < n; ++k) {
    phase = advance_body_phase(phase, in.dt, in.period);
    in.phase = phase;
    s = foot_trajectory(leg, s, in);
    out.push_back(s);
  }
  return out;
}

// Over the ticks in the air (from the last support tick to the first one after them): the peak of z, the largest
// per-tick step and |second difference| / dt^2 of z, and the first step and the touchdown step.
struct PathFigures {
  double peak_z = 0.0, max_step = 0.0, max_accel = 0.0, first_step = 0.0, last_step = 0.0;
};
PathFigures figures(const std::vector<FootState>& ticks, double z0) {
  PathFigures f;
  std::vector<double> z{z0};
  bool seen_air = false;
  for (const FootState& s : ticks) {
    const bool air = s.sub != SubPhase::Support;
    if (!air && seen_air) {
      z.push_back(s.foot_earth.z());
      break;
    }
    if (air) seen_air = true, z.push_back(s.foot_earth.z());
  }
  for (size_t k = 1; k < z.size(); ++k) {
    f.peak_z = std::max(f.peak_z, z[k]);
    f.max_step = std::max(f.max_step, std::abs(z[k] - z[k - 1]));
    if (k >= 2) f.max_accel = std::max(f.max_accel, std::abs(z[k] - 2.0 * z[k - 1] + z[k - 2]) / (kDt * kDt));
  }
  f.first_step = std::abs(z[1] - z[0]);
  f.last_step = std::abs(z[z.size() - 2] - z[z.size() - 3]);  // into the last tick in the air: the touchdown
  return f;
}

TEST(SmoothSwing, MinimumJerkShares) {
  EXPECT_EQ(min_jerk(-0.1), 0.0);
  EXPECT_EQ(min_jerk(0.0), 0.0);
  EXPECT_NEAR(min_jerk(0.5), 0.5, 1e-15);
  EXPECT_EQ(min_jerk(1.0), 1.0);
  EXPECT_EQ(min_jerk(1.2), 1.0);
  EXPECT_NEAR(min_jerk(0.25), 10 * std::pow(0.25, 3) - 15 * std::pow(0.25, 4) + 6 * std::pow(0.25, 5), 1e-15);
  EXPECT_EQ(min_jerk_share(0.3, 0.3), 0.0);
  EXPECT_EQ(min_jerk_share(0.3, 1.0), 1.0);
  // covering the shares in steps composes to the whole path: (1 - w1)(1 - w2) of the way is left
  const double w1 = min_jerk_share(0.2, 0.5), w2 = min_jerk_share(0.5, 0.7);
  EXPECT_NEAR((1.0 - w1) * (1.0 - w2), 1.0 - min_jerk_share(0.2, 0.7), 1e-15);
}

TEST(SmoothSwing, WaveLegLeavesAndMeetsTheGroundAtRest) {
  const int leg = 3;
  const FootTickInput listing_in = input(leg, Gait::Wave, SwingProfile::Listing);
  const FootTickInput smooth_in = input(leg, Gait::Wave, SwingProfile::Smooth);
  const FootState start = standing_at(Vec3(-0.30, 0.95, 0.0), smooth_in);
  const std::vector<FootState> listing = cycle(leg, start, listing_in);
  const std::vector<FootState> smooth = cycle(leg, start, smooth_in);
  ASSERT_EQ(listing.size(), smooth.size());

  // the same sub-phase in every tick, and the touchdown on the same wave touchdown point
  int landed = -1;
  for (size_t k = 0; k < smooth.size(); ++k) {
    EXPECT_EQ(smooth[k].sub, listing[k].sub) << k;
    if (landed < 0 && k > 0 && smooth[k].sub == SubPhase::Support && smooth[k - 1].sub != SubPhase::Support)
      landed = static_cast<int>(k);
  }
  ASSERT_GT(landed, 0);
  const Vec3 td = transform_point(smooth_in.h, wave_touchdown_body(smooth_in.cwv, smooth_in.rates));
  EXPECT_LT((smooth[landed].foot_earth - td).norm(), 1e-12);
  EXPECT_LT((smooth[landed].foot_earth - listing[landed].foot_earth).norm(), 1e-12);

  // during the lift (transfer phase < END_LIFT_PHASE) the foot rises straight up from where it stood
  for (const FootState& s : smooth)
    if (s.sub == SubPhase::Liftoff) {
      EXPECT_EQ(s.foot_earth.x(), start.foot_earth.x());
      EXPECT_EQ(s.foot_earth.y(), start.foot_earth.y());
    }

  const PathFigures l = figures(listing, 0.0), m = figures(smooth, 0.0);
  // the listing: 0.4 m in the lift's 20 ticks at one speed, from the first tick: 20 mm a tick, and a touchdown at
  // the placement's speed
  EXPECT_NEAR(l.first_step, 0.02, 1e-9);
  EXPECT_NEAR(l.last_step, 0.02, 1e-9);
  // smooth: 0.4 sin^2(pi u) peaks at FOOTLIFTHEIGHT mid-transfer; the first and the last tick move it < 0.5 mm
  EXPECT_NEAR(m.peak_z, thesis::kFootLiftHeight, 1e-12);
  EXPECT_LT(m.first_step, 5e-4);
  EXPECT_LT(m.last_step, 5e-4);
  // its vertical acceleration is 0.4 * 2 pi^2 / (1 s)^2 = 7.9 m/s^2 at most; the listing's velocity step is 200 m/s^2
  EXPECT_NEAR(l.max_accel, 200.0, 1e-6);
  EXPECT_LT(m.max_accel, 8.0);
  EXPECT_GT(m.max_accel, 7.5);
}

TEST(SmoothSwing, FtlMiddleLegTakesTheSameFootholds) {
  const int leg = 3;
  FootTickInput in = input(leg, Gait::Ftl, SwingProfile::Smooth);
  FootTickInput listing_in = input(leg, Gait::Ftl, SwingProfile::Listing);
  in.follow_target = listing_in.follow_target = Vec3(0.45, 0.90, 0.0);  // oldfh of leg 1
  const FootState start = standing_at(Vec3(-0.35, 0.95, 0.0), in);
  const std::vector<FootState> smooth = cycle(leg, start, in);
  const std::vector<FootState> listing = cycle(leg, start, listing_in);
  const FootState& end = smooth.back();
  EXPECT_EQ(end.sub, SubPhase::Support);
  // fh is the follow target, oldfh the foothold it left, as in the listing; it lands exactly on fh
  EXPECT_EQ(end.foothold, listing.back().foothold);
  EXPECT_EQ(end.old_foothold, listing.back().old_foothold);
  EXPECT_LT((end.foot_earth - Vec3(0.45, 0.90, 0.0)).norm(), 1e-12);
  EXPECT_TRUE(stands_on_foothold(end));
  // over the ground it moves on a minimum-jerk path from the end of the lift: the first and the last tick of it
  // are short (the listing's transfer goes at one speed, 0.8 m in 60 ticks)
  double first = -1.0, last = 0.0, prev_x = start.foot_earth.x();
  for (const FootState& s : smooth) {
    const double dx = std::abs(s.foot_earth.x() - prev_x);
    prev_x = s.foot_earth.x();
    if (dx == 0.0) continue;
    if (first < 0.0) first = dx;
    last = dx;
  }
  EXPECT_LT(first, 2e-4);
  EXPECT_LT(last, 2e-4);
}

TEST(SmoothSwing, FootOffItsCurveJoinsItWithoutAJump) {
  // a leg that resumes in mid-transfer with its foot on the ground (put down by a hold): the listing's curve would be
  // 0.4 m up there; the offset goes away smoothly and the foot still lands on its target at the end
  const int leg = 3;
  const FootTickInput in = input(leg, Gait::Wave, SwingProfile::Smooth);
  FootState s = standing_at(Vec3(0.0, 0.95, 0.0), in);
  s.sub = SubPhase::Transfer;  // in the air by the phase, on the ground by its position
  s.target = s.foot_earth;
  const double phase0 = 0.5 + 0.5 * 0.5;  // transfer phase 0.5
  const std::vector<FootState> ticks = cycle(leg, s, in, phase0, 60);
  double prev_z = 0.0, max_step = 0.0;
  int landed = -1;
  for (size_t k = 0; k < ticks.size(); ++k) {
    max_step = std::max(max_step, std::abs(ticks[k].foot_earth.z() - prev_z));
    prev_z = ticks[k].foot_earth.z();
    if (landed < 0 && ticks[k].sub == SubPhase::Support) landed = static_cast<int>(k);
  }
  ASSERT_GT(landed, 0);
  EXPECT_LT(max_step, 0.025);  // the nominal curve's largest step is 0.4 pi / 100 = 12.6 mm a tick
  EXPECT_NEAR(ticks[landed].foot_earth.z(), 0.0, 1e-12);
  const Vec3 td = transform_point(in.h, wave_touchdown_body(in.cwv, in.rates));
  EXPECT_LT((ticks[landed].foot_earth - td).head<2>().norm(), 1e-12);
}

TEST(SmoothSwing, DirectionReversedInTheLiftPlacesTheFootWhereItIs) {
  // the wave gait reversed during the lift: the transfer phase jumps from 0.1 to 0.9 (placement); as in the listing
  // the foot goes down where it is, and the height is continuous (sin^2 is symmetric about mid-transfer)
  const int leg = 3;
  FootTickInput in = input(leg, Gait::Wave, SwingProfile::Smooth);
  FootState s = standing_at(Vec3(0.1, 0.95, 0.0), in);
  std::vector<FootState> ticks = cycle(leg, s, in, 0.0, 110);  // 10 ticks into the lift: transfer phase 0.1
  s = ticks.back();
  ASSERT_EQ(s.sub, SubPhase::Liftoff);
  const double z_before = s.foot_earth.z();
  in.period = -kPeriod;
  double phase = 0.55;  // backward: transfer phase (1 - 0.55) / 0.5 = 0.9
  double max_step = 0.0, prev_z = z_before;
  for (int k = 0; k < 30 && s.sub != SubPhase::Support; ++k) {
    in.phase = phase;
    s = foot_trajectory(leg, s, in);
    EXPECT_EQ(s.foot_earth.head<2>(), Vec3(0.1, 0.95, 0.0).head<2>()) << k;
    max_step = std::max(max_step, std::abs(s.foot_earth.z() - prev_z));
    prev_z = s.foot_earth.z();
    phase = advance_body_phase(phase, in.dt, in.period);
  }
  EXPECT_EQ(s.sub, SubPhase::Support);
  EXPECT_NEAR(s.foot_earth.z(), 0.0, 1e-12);
  EXPECT_LT(max_step, 0.01);
}

}  // namespace
}  // namespace asv
