// The creep gait walking (docs/creep.md): the WalkSupervisor and six LegControllers in one loop without LCM, as
// asv_sim runs them. The sub-phase ends (keep_sub_phase_ends) on worked cases, and the FTL chain at the placing
// offset and speed where the listing's period law used to cut placements short (eps 0.01, 1.0 m/s).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "asv/leg_phase.hpp"
#include "asv/placing_sequence.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {
namespace {

TEST(CreepSubPhaseEnds, APlacementIsNotJumpedWhenThePeriodFalls) {
  // one leg (leg 3) in placement at transfer phase 0.99 (leg phase 0.995), the last tick's period 5 s: ft_traj.c
  // reckoned 0.5 x 5 x 0.01 = 0.025 s left, more than dt = 0.01 s, so the foot is not down yet. At 0.8 s the
  // transfer phase would advance by 0.01 / (0.5 x 0.8) = 0.025 and pass the touchdown. The period is lengthened
  // to 0.01 / (0.5 x 0.01 x 0.999) = 2.002 s: the transfer phase then ends at 0.99999, a thousandth of the step
  // short of the touchdown, with 1e-5 s left, and ft_traj.c puts the foot down in this tick.
  PerLeg<double> last{0.1, 0.2, 0.995, 0.3, 0.4, 0.45};
  const double p = keep_sub_phase_ends(0.8, last, 5.0, 0.01);
  EXPECT_NEAR(p, 0.01 / (0.5 * 0.01 * 0.999), 1e-9);
  const double phase = modulus_one(0.995 + 0.01 / p);
  const SubPhaseOf sp = sub_phase_of(phase, p);
  EXPECT_EQ(sp.sub, SubPhase::Placement);
  const double left = 0.5 * p * (1.0 - sp.transfer_phase);
  EXPECT_LE(left, 0.01 * 1.01e-3);
  // a period that does not jump it, or a leg that took its last increment, leaves the period as it is
  EXPECT_EQ(keep_sub_phase_ends(2.5, last, 5.0, 0.01), 2.5);
  last[2] = 0.9985;  // 0.5 x 5 x 0.003 = 0.0075 s left: its last increment was last tick
  EXPECT_EQ(keep_sub_phase_ends(0.8, last, 5.0, 0.01), 0.8);
  // the ends of lift-off (0.2) and transfer (0.8) likewise; the sign (the wave direction) is kept
  last[2] = 0.5 + 0.5 * 0.79;  // transfer phase 0.79: 0.5 x 5 x 0.01 = 0.025 s to BEGIN_PLACE_PHASE
  EXPECT_NEAR(keep_sub_phase_ends(0.8, last, 5.0, 0.01), 2.002, 1e-3);
  last[2] = 0.5 + 0.5 * 0.19;
  EXPECT_NEAR(keep_sub_phase_ends(0.8, last, 5.0, 0.01), 2.002, 1e-3);
  // backward: the transfer phase is (1 - phase) / (1 - beta); phase 0.505 is transfer phase 0.99
  EXPECT_NEAR(keep_sub_phase_ends(-0.8, PerLeg<double>{0.1, 0.2, 0.505, 0.3, 0.4, 0.45}, -5.0, 0.01), -2.002, 1e-3);
  // a change of direction is not limited
  EXPECT_EQ(keep_sub_phase_ends(-0.8, PerLeg<double>{0.1, 0.2, 0.995, 0.3, 0.4, 0.45}, 5.0, 0.01), -0.8);
  // legs in support do not count
  EXPECT_EQ(keep_sub_phase_ends(0.8, PerLeg<double>{0.1, 0.2, 0.3, 0.4, 0.45, 0.49}, 5.0, 0.01), 0.8);
}

struct Loop {
  WalkSupervisor sup;
  std::vector<LegController> legs;
  SupervisorTick last;
  PerLeg<FootState> state{};

  Loop(const WalkConfig& cfg, Gait g) : sup(cfg, g) {
    for (int leg = 1; leg <= kNumLegs; ++leg) legs.emplace_back(leg);
  }
  void step(const DriverInput& in) {
    last = sup.step(in);
    PerLeg<LegTickCommand> cmds;
    for (int leg = 1; leg <= kNumLegs; ++leg) cmds[leg - 1] = leg_tick_command(last, sup, leg);
    for (int leg = 1; leg <= kNumLegs; ++leg) {
      state[leg - 1] = legs[leg - 1].step(cmds[leg - 1]).state;
      sup.update_leg(leg, state[leg - 1], last.tick);
    }
  }
};

DriverInput ftl(double speed, double heading) {
  DriverInput d;
  d.kind = DriverInput::Kind::Motion;
  d.gait = Gait::Ftl;
  d.speed = speed;
  d.heading = heading;
  return d;
}

struct ChainRun {
  double max_support_z = 0.0;  // highest foot reported in support [m]
  double follow_max = 0.0;     // worst touchdown of legs 3..6 from where the leg two ahead last stood [m]
  int follows = 0;
  int cwv_ticks = 0;
};

// Straight at `speed` for 10 s, then `heading` for 10 s. A follower's touchdown is compared with the point its
// leader last stood on before the follower's transfer began (the first following step of each leg is init.c's
// old foothold, where no foot stood, and is skipped).
ChainRun chain_run(const WalkConfig& cfg, double speed, double heading) {
  Loop loop(cfg, Gait::Creep);
  ChainRun r;
  PerLeg<Vec3> left{}, target{};  // where each leg stood before its last lift-off; a follower's target
  PerLeg<bool> has_left{}, has_target{}, first_skipped{};
  PerLeg<FootState> prev{};
  for (int i = 0; i < kNumLegs; ++i) prev[i] = loop.sup.leg(i + 1).state;
  for (int k = 1; k <= static_cast<int>(20.0 / cfg.dt); ++k) {
    loop.step(ftl(speed, k * cfg.dt < 10.0 ? 0.0 : heading));
    r.cwv_ticks += loop.last.warn_cwv ? 1 : 0;
    for (int i = 0; i < kNumLegs; ++i) {
      const FootState& s = loop.state[i];
      if (s.sub != SubPhase::Support && prev[i].sub == SubPhase::Support)
        left[i] = prev[i].foot_earth, has_left[i] = true;
      if (s.sub == SubPhase::Transfer && prev[i].sub != SubPhase::Transfer && i >= 2 && has_left[i - 2])
        target[i] = left[i - 2], has_target[i] = true;
      if (s.sub == SubPhase::Support && prev[i].sub == SubPhase::Placement && has_target[i]) {
        if (first_skipped[i]) {
          r.follow_max = std::max(r.follow_max, (s.foot_earth - target[i]).norm());
          ++r.follows;
        }
        first_skipped[i] = true;
      }
      if (s.sub == SubPhase::Support) r.max_support_z = std::max(r.max_support_z, std::abs(s.foot_earth.z()));
    }
    prev = loop.state;
  }
  return r;
}

TEST(CreepWalk, KeepsTheChainWhereThePeriodFallsWithinAPlacingOffset) {
  // eps 0.01 at 1.0 m/s: with the listing's period law the period falls about sixfold in the tick the first leg
  // of a group touches down (the new supporting leg takes the minimum over from the two still supporting, at
  // 1 - phase/beta of 2 eps and 4 eps), eps T is about one tick, and the next leg of the group jumped from
  // mid-placement past its touchdown: it supported 2 cm above the ground, then higher at every step (0.43 m
  // after 25 s in sequence 25), and its follower stepped onto that height. Now every supporting foot is on the
  // ground and every follower on its leader's foothold.
  for (int n : {25, 1, 13}) {
    WalkConfig cfg;
    cfg.creep = CreepGait{n, 0.01};
    const ChainRun r = chain_run(cfg, 1.0, 0.05);
    EXPECT_LT(r.max_support_z, 1e-9) << "sequence " << n;
    EXPECT_GE(r.follows, 40) << "sequence " << n;
    EXPECT_LT(r.follow_max, 1e-3) << "sequence " << n;
    EXPECT_EQ(r.cwv_ticks, 0) << "sequence " << n;
  }
}

// The body path of a run: 5 s straight at 0.5 m/s, then the gentle turn (heading 0.05 rad) to 20 s.
std::vector<Vec3> body_path(Gait gait, double eps, PeriodLaw law, double dt) {
  WalkConfig cfg;
  cfg.dt = dt;
  cfg.period_law = law;
  if (law == PeriodLaw::Held) cfg.min_period = 1.9;  // [s] the stride 0.95 m at 0.5 m/s: within the FTL chain's
  cfg.creep = CreepGait{25, eps};
  Loop loop(cfg, gait);
  std::vector<Vec3> path;
  const int n = static_cast<int>(std::lround(20.0 / dt));
  for (int k = 1; k <= n; ++k) {
    loop.step(ftl(0.5, k * dt < 5.0 ? 0.0 : 0.05));
    path.push_back(loop.last.pose.position);
  }
  return path;
}

double largest_difference(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double m = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) m = std::max(m, (a[k] - b[k]).head<2>().norm());
  return m;
}

TEST(CreepWalk, WithThePeriodHeldASmallOffsetDiffersFromTheTripodGaitByOrderEpsilon) {
  // docs/creep.md "eps -> 0": with the cycle period held (1.9 s), the legs' events move by (k - 1) eps T and the
  // body path of the creep gait differs from the tripod (FTL) gait's by about 3.5 eps m over this run, halving
  // with eps (measured at dt 0.002 s: 0.0092, 0.0171, 0.0388 m at eps 0.0025, 0.005, 0.01)
  const double dt = 0.002;
  const std::vector<Vec3> tripod = body_path(Gait::Ftl, 0.0, PeriodLaw::Held, dt);
  EXPECT_EQ(largest_difference(body_path(Gait::Creep, 0.0, PeriodLaw::Held, dt), tripod), 0.0);
  std::vector<double> d;
  for (double eps : {0.0025, 0.005, 0.01}) {
    d.push_back(largest_difference(body_path(Gait::Creep, eps, PeriodLaw::Held, dt), tripod));
    EXPECT_GT(d.back(), 2.5 * eps) << "eps " << eps;
    EXPECT_LT(d.back(), 5.0 * eps) << "eps " << eps;
  }
  for (std::size_t i = 1; i < d.size(); ++i) {
    EXPECT_GT(d[i] / d[i - 1], 1.5);
    EXPECT_LT(d[i] / d[i - 1], 2.5);
  }
  // with the listing's period law it does not converge (dt 0.01 s: 0.057, 0.071, 0.093 m): the law stalls the
  // tripod gait at every swap and not the creep gait (docs/creep.md)
  const std::vector<Vec3> ftl_listing = body_path(Gait::Ftl, 0.0, PeriodLaw::Listing, 0.01);
  const double small = largest_difference(body_path(Gait::Creep, 0.0025, PeriodLaw::Listing, 0.01), ftl_listing);
  const double large = largest_difference(body_path(Gait::Creep, 0.01, PeriodLaw::Listing, 0.01), ftl_listing);
  EXPECT_GT(small, 0.03);
  EXPECT_GT(small, 0.5 * large);
}

}  // namespace
}  // namespace asv
