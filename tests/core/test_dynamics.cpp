// Tests for dynamics.{hpp,cpp} and rigid_tree.{hpp,cpp}: hand statics (six and three feet standing), F_d1 = 4 F_z in
// level support and d1's power in straight walking, the ZMP / feasibility agreement, the force rule's balance, and the
// accelerations when dt is halved (docs/dynamics.md "Forces and the ZMP in the controller"). The checks against
// Pinocchio are tests/e2e/test_dynamics.py.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "asv/body_motion.hpp"
#include "asv/dynamics.hpp"
#include "asv/model_table.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {
namespace {

constexpr double kWeight = thesis::kVehicleMass * thesis::kGravity;

DynamicsInput standing(const PerLeg<bool>& support) {
  DynamicsInput in;
  in.pose = Pose();
  for (int leg = 1; leg <= kNumLegs; ++leg) {
    in.foot_earth[leg - 1] = initial_foot_state(leg).foot_earth;
    in.support[leg - 1] = support[leg - 1];
  }
  return in;
}

// The moments of the feet's forces about the model's centre of mass, and their sum.
void expect_static_balance(const DynamicsEstimate& e, const DynamicsInput& in, const char* what) {
  Vec3 f = Vec3::Zero(), m = Vec3::Zero();
  const Vec3 cg(e.cg.x(), e.cg.y(), 0.0);
  for (int i = 0; i < kNumLegs; ++i) {
    f += e.ground.force[i];
    m += (in.foot_earth[i] - cg).cross(e.ground.force[i]);
    if (!in.support[i]) {
      EXPECT_EQ(e.ground.force[i].norm(), 0.0) << what << " leg " << i + 1;
    }
  }
  EXPECT_NEAR(f.z(), kWeight, 1e-9 * kWeight) << what;
  EXPECT_NEAR(f.head<2>().norm(), 0.0, 1e-9 * kWeight) << what;
  EXPECT_NEAR(m.norm(), 0.0, 1e-8 * kWeight) << what;  // moment balance about the centre of mass (lever ~1 m)
  EXPECT_NEAR((e.ground.zmp - e.cg).norm(), 0.0, 1e-9) << what << ": the ZMP is the CG's projection";
  EXPECT_TRUE(e.ground.feasible) << what;
  EXPECT_GT(e.ground.zmp_margin, 0.0) << what;
  EXPECT_NEAR(e.ground.max_friction, 0.0, 1e-9) << what;
}

TEST(Dynamics, ModelTableIsTheModelFile) {
  // the total and the cab's and legs' shares of docs/dynamics.md
  const RigidTree t = asv_tree();
  EXPECT_NEAR(t.total_mass(), 2700.0, 1e-9);
  EXPECT_EQ(t.joint_count(), 18);
  EXPECT_EQ(t.nv(), 24);
  double legs = 0.0;
  for (const auto& r : model::kLinks) legs += r.leg > 0 ? r.mass : 0.0;
  EXPECT_NEAR(legs, model::kLegMassFraction * 2700.0, 1e-9);
}

TEST(Dynamics, SixFeetStandingCarryTheWeight) {
  DynamicsModel m;
  const DynamicsInput in = standing({true, true, true, true, true, true});
  m.step(in);
  const DynamicsEstimate& e = m.step(in);
  expect_static_balance(e, in, "six feet");
  EXPECT_EQ(e.support_mask, 63);
  for (int i = 0; i < kNumLegs; ++i) EXPECT_GT(e.ground.force[i].z(), 0.0) << i + 1;
  // at rest no actuator works
  EXPECT_NEAR(e.power_absolute, 0.0, 1e-9);
}

TEST(Dynamics, ThreeFeetStandingCarryTheWeightDeterminately) {
  for (const PerLeg<bool>& tripod :
       {PerLeg<bool>{true, false, false, true, true, false}, PerLeg<bool>{false, true, true, false, false, true}}) {
    DynamicsModel m;
    const DynamicsInput in = standing(tripod);
    const DynamicsEstimate& e = m.step(in);
    expect_static_balance(e, in, "tripod");
    // three feet: the normal forces are the unique solution of the three balances
    Eigen::Matrix3d a;
    int k = 0;
    for (int i = 0; i < kNumLegs; ++i)
      if (tripod[i]) a.col(k++) = Eigen::Vector3d(1.0, in.foot_earth[i].x(), in.foot_earth[i].y());
    const Eigen::Vector3d f = a.inverse() * Eigen::Vector3d(kWeight, kWeight * e.cg.x(), kWeight * e.cg.y());
    k = 0;
    for (int i = 0; i < kNumLegs; ++i)
      if (tripod[i]) {
        EXPECT_NEAR(e.ground.force[i].z(), f[k++], 1e-9 * kWeight) << "leg " << i + 1;
      }
  }
}

TEST(Dynamics, VerticalActuatorCarriesFourTimesTheFootForce) {
  // static tripod: F_d1 = 4 cos(theta) (F_z - the weight of the d1 stage and below), so F_d1 ~ 4 F_z within the
  // share of the leg's own weight (thigh and shank: 60 % of 90 kg against ~8.8 kN)
  DynamicsModel m;
  const DynamicsInput in = standing({true, false, false, true, true, false});
  const DynamicsEstimate& e = m.step(in);
  double below = 0.0;
  for (const auto& r : model::kLinks)
    if (r.leg == 1 && r.actuator != 2 && r.mass > 0.0) below += r.mass;  // thigh and shank
  for (int i : {0, 3, 4}) {
    const double fz = e.ground.force[i].z();
    const double c = std::cos(e.legs[i].q.theta);
    EXPECT_NEAR(e.legs[i].actuator.x(), 4.0 * c * (fz - below * thesis::kGravity), 1e-6 * fz) << "leg " << i + 1;
    // ~ 4 F_z: within the leg's own weight below d1 and the hip roll's cosine
    EXPECT_NEAR(e.legs[i].actuator.x() / (4.0 * fz), 1.0, below * thesis::kGravity / fz + (1.0 - c) + 1e-6)
        << "leg " << i + 1;
    EXPECT_NEAR(e.legs[i].actuator.y(), 0.0, 1e-6 * fz) << "no horizontal load on d2 at rest";
  }
  // a leg in the air holds only its own weight
  EXPECT_NEAR(e.legs[1].actuator.x(), -4.0 * std::cos(e.legs[1].q.theta) * below * thesis::kGravity, 1e-6 * 1000.0);
}

struct Loop {
  WalkConfig cfg;
  WalkSupervisor sup;
  std::vector<LegController> legs;
  SupervisorTick last;
  PerLeg<LegTickResult> results{};
  explicit Loop(double dt, Gait g = Gait::Wave) : cfg(config(dt)), sup(cfg, g) {
    for (int leg = 1; leg <= kNumLegs; ++leg) legs.emplace_back(leg);
  }
  static WalkConfig config(double dt) {
    WalkConfig c;
    c.dt = dt;
    return c;
  }
  void step(const DriverInput& in) {
    last = sup.step(in);
    PerLeg<LegTickCommand> cmds{};
    for (int leg = 1; leg <= kNumLegs; ++leg) cmds[leg - 1] = leg_tick_command(last, sup, leg);
    for (int leg = 1; leg <= kNumLegs; ++leg) {
      results[leg - 1] = legs[leg - 1].step(cmds[leg - 1]);
      sup.update_leg(leg, results[leg - 1].state, last.tick);
    }
  }
  DynamicsInput input() const {
    DynamicsInput in;
    in.dt = cfg.dt;
    in.pose = last.pose;
    in.rates = last.rates;
    for (int i = 0; i < kNumLegs; ++i) {
      in.foot_earth[i] = results[i].state.foot_earth;
      in.support[i] = results[i].state.sub == SubPhase::Support;
    }
    return in;
  }
};

DriverInput wave(double vx, double vy = 0.0, double wz = 0.0) {
  DriverInput d;
  d.kind = DriverInput::Kind::Motion;
  d.gait = Gait::Wave;
  d.vx = vx, d.vy = vy, d.wz = wz;
  return d;
}

TEST(Dynamics, StraightWalkingLoadsD1WithFourTimesTheFootForceAndNoPower) {
  Loop loop(0.01);
  DynamicsModel m;
  int checked = 0;
  double d1_power = 0.0, power = 0.0, worst = 0.0;
  double below = 0.0;  // thigh and shank of a leg
  for (const auto& r : model::kLinks)
    if (r.leg == 1 && r.actuator != 2 && r.mass > 0.0) below += r.mass;
  for (int k = 1; k <= 800; ++k) {
    loop.step(wave(0.4));
    const DynamicsEstimate& e = m.step(loop.input());
    if (k < 300) continue;  // steady: the rate filter has settled (tau2 = 0.25 s)
    for (int i = 0; i < kNumLegs; ++i) {
      if (!(e.support_mask & (1 << i))) continue;
      const double fz = e.ground.force[i].z();
      // steady straight walking is quasi-static for a supporting leg: F_d1 = 4 cos(theta) (F_z - m_below g)
      const double c = std::cos(e.legs[i].q.theta);
      EXPECT_NEAR(e.legs[i].actuator.x(), 4.0 * c * (fz - below * thesis::kGravity), 1e-4 * 4.0 * fz)
          << "tick " << k << " leg " << i + 1;
      worst = std::max(worst, std::abs(e.legs[i].actuator.x() / (4.0 * fz) - 1.0) - below * thesis::kGravity / fz);
      d1_power += std::abs(e.legs[i].power.x());
      ++checked;
    }
    power += e.power_absolute;
  }
  EXPECT_GT(checked, 1000);
  EXPECT_LT(worst, 0.01) << "F_d1 / 4 F_z beyond the leg's own weight";
  RecordProperty("worst_fd1_excess", std::to_string(worst));
  // in level straight support the foot keeps its height and lateral place under the hip: d1 does not move
  EXPECT_LT(d1_power, 1e-6 * power) << "d1 " << d1_power << " W of " << power << " W in all";
  EXPECT_GT(power, 0.0);
}

TEST(Dynamics, ZmpOutsideTheSupportIffNoNonNegativeDistribution) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int feasible = 0, infeasible = 0, pulling = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    PerLeg<Vec3> feet{};
    PerLeg<bool> support{};
    int n = 0;
    for (int i = 0; i < kNumLegs; ++i) {
      const FootState s = initial_foot_state(i + 1);
      feet[i] = s.foot_earth + Vec3(0.4 * u(rng), 0.3 * u(rng), 0.0);
      support[i] = u(rng) > -0.2;
      n += support[i];
    }
    if (n == 0) continue;
    // a wrench: about the weight, pushed and tilted, so that the ZMP falls inside and outside
    const Vec3 f(3000.0 * u(rng), 3000.0 * u(rng), kWeight * (1.0 + 0.3 * u(rng)));
    const Vec3 zmp(1.5 * u(rng), 1.2 * u(rng), 0.0);
    const Vec3 mom = zmp.cross(f) + Vec3(0.0, 0.0, 2000.0 * u(rng));
    const GroundForces g = distribute_ground_forces(feet, support, f, mom);
    ASSERT_NEAR((g.zmp - zmp.head<2>()).norm(), 0.0, 1e-9);
    if (std::abs(g.zmp_margin) < 1e-9) continue;
    EXPECT_EQ(g.feasible, g.zmp_margin > 0.0) << "trial " << trial << " margin " << g.zmp_margin;
    (g.feasible ? feasible : infeasible)++;
    if (g.feasible) {
      for (int i = 0; i < kNumLegs; ++i) EXPECT_GE(g.force[i].z(), 0.0);
    } else if (g.spanned) {  // three feet or more, not in a line: the least-norm balance makes some foot pull
      EXPECT_NE(g.pulling_mask, 0) << trial;
      ++pulling;
    }
    // the rule balances the whole wrench wherever three feet span the ground (always, with a positive margin)
    if (g.zmp_margin > 1e-6) {
      Vec3 sf = Vec3::Zero(), sm = Vec3::Zero();
      for (int i = 0; i < kNumLegs; ++i) sf += g.force[i], sm += feet[i].cross(g.force[i]);
      EXPECT_NEAR((sf - f).norm(), 0.0, 1e-8 * kWeight) << trial;
      EXPECT_NEAR((sm - mom).norm(), 0.0, 1e-7 * kWeight) << trial;
    }
  }
  EXPECT_GT(feasible, 500);
  EXPECT_GT(infeasible, 500);
  EXPECT_GT(pulling, 300);
}

TEST(Dynamics, PureTranslationNeedsTheSameFrictionAtEveryFoot) {
  PerLeg<Vec3> feet{};
  PerLeg<bool> support{};
  for (int i = 0; i < kNumLegs; ++i) feet[i] = initial_foot_state(i + 1).foot_earth, support[i] = true;
  const Vec3 f(0.1 * kWeight, -0.05 * kWeight, kWeight);
  const Vec3 zmp(0.05, 0.02, 0.0);
  const GroundForces g = distribute_ground_forces(feet, support, f, zmp.cross(f));
  for (int i = 0; i < kNumLegs; ++i) EXPECT_NEAR(g.friction[i], std::hypot(0.1, 0.05), 1e-12) << i + 1;
}

// Peaks of |joint acceleration| over a walk that starts, turns and stops, per joint kind, three ways.
struct Peaks {
  Vec3 raw = Vec3::Zero(), analytic = Vec3::Zero(), filtered = Vec3::Zero(), analytic_air = Vec3::Zero();
  double body = 0.0;
};

Peaks walk_peaks(double dt) {
  Loop loop(dt);
  DynamicsModel m;
  Peaks p;
  const int n = static_cast<int>(std::lround(12.0 / dt));
  for (int k = 1; k <= n; ++k) {
    const double t = k * dt;
    loop.step(t < 4.0 ? wave(0.5) : t < 8.0 ? wave(0.5, 0.1, 0.1) : wave(0.0));
    const DynamicsEstimate& e = m.step(loop.input());
    for (int i = 0; i < kNumLegs; ++i) {
      const LegDynamics& l = e.legs[i];
      p.raw = p.raw.cwiseMax(l.qdd_raw.cwiseAbs());
      p.filtered = p.filtered.cwiseMax(l.qdd_filtered.cwiseAbs());
      // analytic where the generator has them: a supporting foot (fixed); a foot in the air is taken at its
      // sub-phase's constant speed, whose changes (and the wave transfer's drifting target) are not in it
      if (e.support_mask & (1 << i))
        p.analytic = p.analytic.cwiseMax(l.qdd_analytic.cwiseAbs());
      else
        p.analytic_air = p.analytic_air.cwiseMax(l.qdd_analytic.cwiseAbs());
    }
    p.body = std::max(p.body, e.body_accel.norm());
  }
  return p;
}

TEST(Dynamics, AnalyticAndFilteredPeaksDoNotDependOnDtRawOnesScaleWithItsInverse) {
  const Peaks a = walk_peaks(0.01), b = walk_peaks(0.005);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(b.analytic[k] / a.analytic[k], 1.0, 0.05)
        << "joint " << k << ": " << a.analytic[k] << " " << b.analytic[k];
    EXPECT_NEAR(b.filtered[k] / a.filtered[k], 1.0, 0.05)
        << "joint " << k << ": " << a.filtered[k] << " " << b.filtered[k];
    EXPECT_GT(b.raw[k] / a.raw[k], 1.6) << "joint " << k << ": " << a.raw[k] << " " << b.raw[k];
    RecordProperty("raw_ratio_" + std::to_string(k), std::to_string(b.raw[k] / a.raw[k]));
    RecordProperty("analytic_ratio_" + std::to_string(k), std::to_string(b.analytic[k] / a.analytic[k]));
    RecordProperty("filtered_ratio_" + std::to_string(k), std::to_string(b.filtered[k] / a.filtered[k]));
    RecordProperty("air_analytic_ratio_" + std::to_string(k), std::to_string(b.analytic_air[k] / a.analytic_air[k]));
    std::printf(
        "joint %d peaks at dt 0.01 / 0.005: raw %.4g / %.4g, analytic (support) %.4g / %.4g, filtered %.4g / "
        "%.4g, analytic in the air %.4g / %.4g\n",
        k, a.raw[k], b.raw[k], a.analytic[k], b.analytic[k], a.filtered[k], b.filtered[k], a.analytic_air[k],
        b.analytic_air[k]);
  }
  EXPECT_NEAR(b.body / a.body, 1.0, 0.05);
}

TEST(Dynamics, RejectsABadFilterAndABadTree) {
  DynamicsConfig c;
  c.filter_tau = 0.0;
  EXPECT_THROW(DynamicsModel{c}, std::invalid_argument);
  std::vector<TreeLink> links(2);
  links[1].parent = 1;  // not an earlier link
  EXPECT_THROW(RigidTree{links}, std::invalid_argument);
}

}  // namespace
}  // namespace asv
