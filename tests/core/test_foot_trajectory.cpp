// Tests for foot_trajectory.{hpp,cpp} and foothold_selection.{hpp,cpp} (ft_traj.c; docs/conventions.md "Foot
// trajectories"): one leg driven through whole cycles with a fixed body pose, the sub-phase
// sequence and boundaries, the FTL foothold chain, wave touchdown points and FTL front footholds.
#include <gtest/gtest.h>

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

struct Tick {
  double phase;
  SubPhaseOf sp;
  FootState s;
};

FootTickInput make_input(const Pose& pose, const BodyRates& rates, int leg, Gait gait) {
  FootTickInput in;
  in.gait = gait;
  in.h = homogeneous_transform(pose);
  in.invh = inverse_transform(in.h);
  in.rates = rates;
  in.period = kPeriod;
  in.cwv = constrained_working_volume(leg);
  in.dt = kDt;
  return in;
}

// Drive `leg` for n ticks; the phase is advanced before each tick as leg_phase.c does.
std::vector<Tick> drive(int leg, FootState s, FootTickInput in, double phase0, int n) {
  std::vector<Tick> out;
  double phase = phase0;
  for (int k = 0; k < n; ++k) {
    phase = advance_body_phase(phase, in.dt, in.period);
    in.phase = phase;
    s = foot_trajectory(leg, s, in);
    out.push_back({phase, sub_phase_of(phase, in.period), s});
  }
  return out;
}

TEST(FootTrajectory, InitialFootState) {
  // init.c: leg 1 fh = (1.55 + 3.10/12, 0.95, 0), oldfh = fh - (3.10/3, 0, 0), body foot at the centre
  const FootState s1 = initial_foot_state(1);
  EXPECT_NEAR(s1.foothold.x(), 1.55 + 3.10 / 12.0, 1e-12);
  EXPECT_NEAR(s1.foothold.y(), 0.95, 1e-12);
  EXPECT_EQ(s1.foothold.z(), 0.0);
  EXPECT_NEAR(s1.old_foothold.x(), 1.55 + 3.10 / 12.0 - 3.10 / 3.0, 1e-12);
  EXPECT_EQ(s1.foot_earth, s1.foothold);
  EXPECT_TRUE(s1.foot_body.isApprox(Vec3(1.55, 0.95, -1.60)));
  EXPECT_EQ(s1.sub, SubPhase::Support);
  // leg 2: minus sign
  EXPECT_NEAR(initial_foot_state(2).foothold.x(), 1.55 - 3.10 / 12.0, 1e-12);
  EXPECT_NEAR(initial_foot_state(3).foothold.x(), -3.10 / 12.0, 1e-12);
  EXPECT_NEAR(initial_foot_state(4).foothold.x(), 3.10 / 12.0, 1e-12);
  EXPECT_NEAR(initial_foot_state(5).foothold.x(), -1.55 + 3.10 / 12.0, 1e-12);
  EXPECT_NEAR(initial_foot_state(6).foothold.x(), -1.55 - 3.10 / 12.0, 1e-12);
  EXPECT_NEAR(initial_foot_state(6).foothold.y(), -0.95, 1e-12);
}

TEST(FootTrajectory, WaveCycleOfOneLeg) {
  // leg 3 (middle left), body fixed at (0, 0, 1.6), level: earth z of a foot = body z + 1.6.
  // Ordered rates vx = 0.5 only feed the touchdown point: centre (0, 0.95, -1.6) + 0.9 * 0.6 in x
  // -> body (0.54, 0.95, -1.6) -> earth (0.54, 0.95, 0).
  const int leg = 3;
  Pose pose;  // (0, 0, 1.6)
  BodyRates rates;
  rates.trans.x() = 0.5;
  const FootTickInput in = make_input(pose, rates, leg, Gait::Wave);
  const Vec3 td = transform_point(in.h, wave_touchdown_body(in.cwv, rates));
  EXPECT_NEAR(td.x(), 0.54, 1e-12);
  EXPECT_NEAR(td.y(), 0.95, 1e-12);
  EXPECT_NEAR(td.z(), 0.0, 1e-12);

  FootState s;
  s.sub = SubPhase::Support;
  s.foot_earth = Vec3(-0.30, 0.95, 0.0);
  s.foot_body = transform_point(in.invh, s.foot_earth);
  s.foothold = s.foot_earth;
  s.target = s.foot_earth;
  const Vec3 start = s.foot_earth;
  // 2 whole cycles + a bit: 420 ticks of 0.005 phase
  const std::vector<Tick> ticks = drive(leg, s, in, 0.0, 420);

  // sub-phase sequence and counts in the first cycle (ticks 0..199 -> phases 0.005..1.0)
  std::vector<SubPhase> seq;
  for (const Tick& t : ticks)
    if (seq.empty() || seq.back() != t.s.sub) seq.push_back(t.s.sub);
  const std::vector<SubPhase> expect_seq = {SubPhase::Support,   SubPhase::Liftoff,   SubPhase::Transfer,
                                            SubPhase::Placement, SubPhase::Support,   SubPhase::Liftoff,
                                            SubPhase::Transfer,  SubPhase::Placement, SubPhase::Support};
  ASSERT_EQ(seq, expect_seq);

  Vec3 prev = start;
  SubPhase prev_sub = SubPhase::Support;
  double prev_tp = -1.0;
  int n_lift = 0, n_trans = 0, n_place = 0;
  for (size_t k = 0; k < ticks.size(); ++k) {
    const Tick& t = ticks[k];
    const FootState& f = t.s;
    const bool last_of_sub = k + 1 < ticks.size() && ticks[k + 1].s.sub != f.sub;
    const bool first_cycle = k < 199;  // tick 199 reaches phase 1 = 0: the second cycle's support
    EXPECT_EQ(f.sub, t.sp.sub) << k;
    // body-frame foot is always invh * earth foot
    EXPECT_LT((f.foot_body - transform_point(in.invh, f.foot_earth)).cwiseAbs().maxCoeff(), 1e-15) << k;
    // transitions happen exactly at the transfer-phase boundaries 0 / 0.2 / 0.8
    if (f.sub != prev_sub) {
      if (f.sub == SubPhase::Liftoff) {
        EXPECT_GE(t.sp.transfer_phase, 0.0) << k;
      }
      if (f.sub == SubPhase::Transfer) {
        EXPECT_GE(t.sp.transfer_phase, 0.2) << k;
        EXPECT_LT(prev_tp, 0.2) << k;
      }
      if (f.sub == SubPhase::Placement) {
        EXPECT_GE(t.sp.transfer_phase, 0.8) << k;
        EXPECT_LT(prev_tp, 0.8) << k;
      }
    }
    switch (f.sub) {
      case SubPhase::Support:
        // fixed in the earth frame, exactly
        EXPECT_EQ(f.foot_earth, prev) << k;
        if (k < 99) {
          EXPECT_EQ(f.foot_earth, start) << k;
        }
        break;
      case SubPhase::Liftoff:
        if (first_cycle) ++n_lift;
        EXPECT_EQ(f.foot_earth.x(), prev.x()) << k;
        EXPECT_EQ(f.foot_earth.y(), prev.y()) << k;
        EXPECT_GT(f.foot_earth.z(), prev.z()) << k;
        EXPECT_LE(f.foot_earth.z(), 0.40) << k;
        EXPECT_EQ(f.target.z(), 0.40) << k;
        if (last_of_sub) {
          EXPECT_EQ(f.foot_earth.z(), 0.40) << "lift-off must end exactly at +0.40 m, tick " << k;
        }
        break;
      case SubPhase::Transfer:
        if (first_cycle) ++n_trans;
        EXPECT_EQ(f.foot_earth.z(), 0.40) << k;  // constant height
        // moves toward the target in x (monotonically, never past it)
        EXPECT_GE(f.foot_earth.x(), prev.x()) << k;
        EXPECT_LE(f.foot_earth.x(), td.x() + 1e-12) << k;
        EXPECT_NEAR(f.foot_earth.y(), 0.95, 1e-12) << k;
        EXPECT_LT((f.target - td).cwiseAbs().maxCoeff(), 1e-15) << k;
        if (last_of_sub) {
          EXPECT_EQ(f.foot_earth.x(), f.target.x()) << "transfer must end on the touchdown target, tick " << k;
          EXPECT_EQ(f.foot_earth.y(), f.target.y()) << k;
        }
        break;
      case SubPhase::Placement:
        if (first_cycle) ++n_place;
        EXPECT_EQ(f.foot_earth.x(), prev.x()) << k;
        EXPECT_EQ(f.foot_earth.y(), prev.y()) << k;
        EXPECT_LT(f.foot_earth.z(), prev.z()) << k;
        EXPECT_GE(f.foot_earth.z(), -1e-12) << k;
        if (last_of_sub) {
          EXPECT_NEAR(f.foot_earth.z(), 0.0, 1e-12) << "placement ends on the ground, tick " << k;
        }
        break;
    }
    prev = f.foot_earth;
    prev_sub = f.sub;
    prev_tp = t.sp.transfer_phase;
  }
  // 100 ticks of swing: about 20 lift-off, 60 transfer, 20 placement (+-1 at the rounded boundaries)
  EXPECT_NEAR(n_lift, 20, 1);
  EXPECT_NEAR(n_trans, 60, 1);
  EXPECT_NEAR(n_place, 20, 1);
  EXPECT_EQ(n_lift + n_trans + n_place, 100);
  // after the first touchdown the foot stands on the touchdown target
  EXPECT_NEAR(ticks[205].s.foot_earth.x(), 0.54, 1e-12);
  EXPECT_NEAR(ticks[205].s.foot_earth.z(), 0.0, 1e-12);
  EXPECT_EQ(ticks[205].s.sub, SubPhase::Support);
}

TEST(FootTrajectory, LiftoffMovesByDtOverRemainingTime) {
  // first lift-off tick at phase 0.505 (transfer phase 0.01): lift time = 1 s * (0.2 - 0.01) = 0.19 s;
  // z = 0 + (0.40 - 0) * 0.01 / 0.19
  const int leg = 1;
  const FootTickInput in0 = make_input(Pose{}, BodyRates{}, leg, Gait::Wave);
  FootState s = initial_foot_state(leg);
  FootTickInput in = in0;
  in.phase = 0.505;
  const FootState a = foot_trajectory(leg, s, in);
  EXPECT_EQ(a.sub, SubPhase::Liftoff);
  EXPECT_NEAR(a.foot_earth.z(), 0.40 * 0.01 / 0.19, 1e-12);
  EXPECT_NEAR(a.target.z(), 0.40, 1e-15);
  EXPECT_EQ(a.foot_earth.x(), s.foot_earth.x());
  // the lift target is set once (first entry): a second tick keeps it
  in.phase = 0.51;
  const FootState b = foot_trajectory(leg, a, in);
  EXPECT_EQ(b.target.z(), a.target.z());
  EXPECT_NEAR(b.foot_earth.z(), a.foot_earth.z() + (0.40 - a.foot_earth.z()) * 0.01 / 0.18, 1e-12);
}

TEST(FootTrajectory, FtlFrontLegTakesProjectedFoothold) {
  // leg 1, FTL, body at (5, 2, 1.6) with yaw 0.3; rates vx 0.5 straight ahead.
  const int leg = 1;
  Pose pose;
  pose.position = Vec3(5.0, 2.0, 1.6);
  pose.yaw = 0.3;
  BodyRates rates;
  rates.trans.x() = 0.5;
  FootTickInput in = make_input(pose, rates, leg, Gait::Ftl);
  FootState s;
  s.sub = SubPhase::Support;
  s.foot_earth = transform_point(in.h, Vec3(1.2, 0.95, -1.6));
  s.foot_body = Vec3(1.2, 0.95, -1.6);
  s.foothold = s.foot_earth;
  s.old_foothold = Vec3(-9, -9, 0);
  s.target = s.foot_earth;
  const Vec3 old_fh = s.foothold;
  const Vec3 expect_fh = transform_point(in.h, ftl_front_foothold_body(leg, rates));
  // body foothold straight ahead: (1.55 + 0.21666 * 3.10, 0.82, -1.60)
  EXPECT_NEAR(ftl_front_foothold_body(leg, rates).x(), 1.55 + 0.21666 * 3.10, 1e-12);

  double phase = 0.0;
  bool seen_transfer = false;
  BodyRates later = rates;
  later.rot.z() = 0.3;  // rates change during the transfer: the FTL target must not follow
  for (int k = 0; k < 200; ++k) {
    phase = advance_body_phase(phase, kDt, kPeriod);
    in.phase = phase;
    if (seen_transfer) in.rates = later;
    s = foot_trajectory(leg, s, in);
    if (s.sub == SubPhase::Transfer || s.sub == SubPhase::Placement) {
      if (!seen_transfer) {
        EXPECT_LT((s.foothold - expect_fh).cwiseAbs().maxCoeff(), 1e-15) << k;
        EXPECT_EQ(s.old_foothold, old_fh) << k;
      }
      seen_transfer = true;
      EXPECT_LT((s.foothold - expect_fh).cwiseAbs().maxCoeff(), 1e-15) << "foothold moved at tick " << k;
      EXPECT_EQ(s.old_foothold, old_fh);
      EXPECT_EQ(s.target.x(), s.foothold.x());
    }
    if (s.sub == SubPhase::Placement) {
      // the transfer ended on the foothold
      EXPECT_EQ(s.foot_earth.x(), expect_fh.x()) << k;
      EXPECT_EQ(s.foot_earth.y(), expect_fh.y()) << k;
    }
  }
  EXPECT_TRUE(seen_transfer);
  // back in support, on the ground at the FTL foothold (earth z = 1.6 - 1.6 = 0)
  EXPECT_EQ(s.sub, SubPhase::Support);
  EXPECT_NEAR(s.foot_earth.x(), expect_fh.x(), 1e-12);
  EXPECT_NEAR(s.foot_earth.y(), expect_fh.y(), 1e-12);
  EXPECT_NEAR(s.foot_earth.z(), 0.0, 1e-12);
  EXPECT_NEAR(expect_fh.z(), 0.0, 1e-12);
}

TEST(FootTrajectory, FtlMiddleLegTakesFollowTarget) {
  const int leg = 3;
  BodyRates rates;
  rates.trans.x() = 0.5;
  FootTickInput in = make_input(Pose{}, rates, leg, Gait::Ftl);
  const Vec3 follow(0.45, 0.90, 0.0);
  in.follow_target = follow;
  FootState s;
  s.sub = SubPhase::Support;
  s.foot_earth = Vec3(-0.4, 0.95, 0.0);
  s.foot_body = transform_point(in.invh, s.foot_earth);
  s.foothold = s.foot_earth;
  s.target = s.foot_earth;
  const Vec3 old_fh = s.foothold;
  double phase = 0.0;
  bool seen = false;
  for (int k = 0; k < 200; ++k) {
    phase = advance_body_phase(phase, kDt, kPeriod);
    in.phase = phase;
    if (seen) in.follow_target = Vec3(7.0, 7.0, 0.0);  // later changes must not move the target
    s = foot_trajectory(leg, s, in);
    if (s.sub == SubPhase::Transfer) {
      seen = true;
      EXPECT_EQ(s.foothold, follow) << k;
      EXPECT_EQ(s.old_foothold, old_fh) << k;
    }
  }
  ASSERT_TRUE(seen);
  EXPECT_EQ(s.sub, SubPhase::Support);
  EXPECT_NEAR(s.foot_earth.x(), 0.45, 1e-12);
  EXPECT_NEAR(s.foot_earth.y(), 0.90, 1e-12);
  EXPECT_NEAR(s.foot_earth.z(), 0.0, 1e-12);
}

TEST(FootholdSelection, WaveTouchdown) {
  // at rest: the volume centre
  for (int leg = 1; leg <= 6; ++leg) {
    const WorkingVolume v = constrained_working_volume(leg);
    EXPECT_EQ(wave_touchdown_body(v, BodyRates{}), v.center()) << leg;
  }
  // vx = 0.5: x = centre + 0.9 * (max - centre) = 1.55 + 0.9 * 0.60 = 2.09 (leg 1)
  BodyRates r;
  r.trans.x() = 0.5;
  const WorkingVolume v1 = constrained_working_volume(1);
  Vec3 p = wave_touchdown_body(v1, r);
  EXPECT_NEAR(p.x(), 1.55 + 0.9 * (2.15 - 1.55), 1e-12);
  EXPECT_NEAR(p.y(), 0.95, 1e-15);
  EXPECT_NEAR(p.z(), -1.60, 1e-15);
  // vx = -0.5: toward x.min: 1.55 - 0.9 * 0.60 = 1.01
  r.trans.x() = -0.5;
  EXPECT_NEAR(wave_touchdown_body(v1, r).x(), 1.55 - 0.54, 1e-12);
  // lateral vy = 0.1 with vx = 0.5 on leg 1: x time 1.2 s, y time (1.31 - 0.95)/0.1 = 3.6 s
  // -> t = 1.2: (1.55 + 0.5*1.08, 0.95 + 0.1*1.08)
  r.trans = Vec3(0.5, 0.1, 0.0);
  p = wave_touchdown_body(v1, r);
  EXPECT_NEAR(p.x(), 1.55 + 0.54, 1e-12);
  EXPECT_NEAR(p.y(), 0.95 + 0.108, 1e-12);
  // pure yaw wz = 0.2 on leg 3 (centre (0, 0.95, -1.6)): v = w x c = (-0.19, 0, 0);
  // x time (0 - (-0.60))/0.19 = 3.158 s -> x = -0.9 * 0.60 = -0.54
  BodyRates w;
  w.rot.z() = 0.2;
  p = wave_touchdown_body(constrained_working_volume(3), w);
  EXPECT_NEAR(p.x(), -0.54, 1e-12);
  EXPECT_NEAR(p.y(), 0.95, 1e-15);
}

TEST(FootholdSelection, FtlFrontFoothold) {
  // straight ahead: x = HALFLENGTH + 0.21666 * LENGTH = 1.55 + 0.671646 = 2.221646, y = +-0.82
  BodyRates r;
  r.trans.x() = 0.5;
  const Vec3 a = ftl_front_foothold_body(1, r), b = ftl_front_foothold_body(2, r);
  EXPECT_NEAR(a.x(), 2.221646, 1e-12);
  EXPECT_NEAR(a.y(), 0.82, 1e-15);
  EXPECT_NEAR(a.z(), -1.60, 1e-15);
  EXPECT_NEAR(b.x(), 2.221646, 1e-12);
  EXPECT_NEAR(b.y(), -0.82, 1e-15);
  EXPECT_NEAR(b.z(), -1.60, 1e-15);
  // heading: vy + wz * HALFLENGTH = 0.05 + 0.1 * 1.55 = 0.205 against vx 0.5
  r.trans.y() = 0.05;
  r.rot.z() = 0.1;
  const double hd = std::atan2(0.205, 0.5);
  EXPECT_NEAR(steering_point_heading(r), hd, 1e-15);
  const double d = 0.21666 * 3.10;
  for (int leg : {1, 2}) {
    const Vec3 f = ftl_front_foothold_body(leg, r);
    const double yc = leg == 1 ? 0.82 : -0.82;
    EXPECT_NEAR(f.y(), yc, 1e-15);
    EXPECT_NEAR(f.x(), 1.55 + d * std::cos(hd) - (yc - d * std::sin(hd)) * std::tan(hd), 1e-12);
    // geometric meaning: the foothold lies on the perpendicular to the velocity through the point
    // P = steering point + d (cos hd, sin hd)
    const Eigen::Vector2d pp(1.55 + d * std::cos(hd), d * std::sin(hd));
    const Eigen::Vector2d u(std::cos(hd), std::sin(hd));
    EXPECT_NEAR((Eigen::Vector2d(f.x(), f.y()) - pp).dot(u), 0.0, 1e-12) << leg;
  }
}

}  // namespace
}  // namespace asv
