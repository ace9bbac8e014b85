// Tests for leg_phase.{hpp,cpp} (leg_phase.c, init.c relative phases, toolbox.c modulus_one,
// ft_traj.c transfer phase and sub-phase boundaries END_LIFT_PHASE 0.2 / BEGIN_PLACE_PHASE 0.8).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "asv/leg_phase.hpp"

namespace asv {
namespace {

TEST(LegPhase, ModulusOne) {
  EXPECT_EQ(modulus_one(0.0), 0.0);
  EXPECT_EQ(modulus_one(0.25), 0.25);
  EXPECT_EQ(modulus_one(1.0), 0.0);  // exactly 1 -> 0
  EXPECT_EQ(modulus_one(2.0), 0.0);
  EXPECT_EQ(modulus_one(1.25), 0.25);
  EXPECT_EQ(modulus_one(3.75), 0.75);
  EXPECT_EQ(modulus_one(-0.25), 0.75);
  EXPECT_EQ(modulus_one(-1.0), 0.0);
  EXPECT_EQ(modulus_one(-2.5), 0.5);
  // a tiny negative value must not come back as 1.0 (1 - 1e-18 rounds to 1)
  const double m = modulus_one(-1e-18);
  EXPECT_GE(m, 0.0);
  EXPECT_LT(m, 1.0);
  EXPECT_LT(modulus_one(std::nextafter(1.0, 0.0)), 1.0);
  std::mt19937 rng(1u);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  for (int n = 0; n < 1000; ++n) {
    const double v = u(rng);
    const double w = modulus_one(v);
    EXPECT_GE(w, 0.0);
    EXPECT_LT(w, 1.0);
    EXPECT_NEAR(v - w, std::round(v - w), 1e-12);
  }
}

TEST(LegPhase, RelativePhases) {
  // init.c with beta 0.5: {0, 0.5, beta, beta - 0.5, 2 beta - 1, mod1(2 beta - 0.5)} = {0, .5, .5, 0, 0, .5}
  const PerLeg<double> rel = relative_phases();
  const PerLeg<double> expect = {0.0, 0.5, 0.5, 0.0, 0.0, 0.5};
  EXPECT_EQ(rel, expect);
  // beta = 0.75: {0, 0.5, 0.75, 0.25, 0.5, mod1(1.0) = 0}
  const PerLeg<double> r75 = relative_phases(0.75);
  const PerLeg<double> e75 = {0.0, 0.5, 0.75, 0.25, 0.5, 0.0};
  EXPECT_EQ(r75, e75);
}

TEST(LegPhase, TripodsHalfAPeriodApart) {
  const PerLeg<double> rel = relative_phases();
  for (int n = 0; n <= 1000; ++n) {
    const double bp = n / 1000.0 * 0.999999;
    const PerLeg<double> ph = leg_phases(bp, rel);
    // tripod (1,4,5) shares one phase, (2,3,6) another
    EXPECT_EQ(ph[0], ph[3]);
    EXPECT_EQ(ph[0], ph[4]);
    EXPECT_EQ(ph[1], ph[2]);
    EXPECT_EQ(ph[1], ph[5]);
    // and they differ by 0.5 mod 1
    const double diff = modulus_one(ph[0] - ph[1]);
    EXPECT_NEAR(diff, 0.5, 1e-12) << bp;
    for (double p : ph) {
      EXPECT_GE(p, 0.0);
      EXPECT_LT(p, 1.0);
    }
    // exactly one tripod is in support (phase < beta) at any body phase
    EXPECT_NE(ph[0] < 0.5, ph[1] < 0.5) << bp;
  }
  // leg phase = body phase - rel: body phase 0.1 -> tripod 1 at 0.1, tripod 2 at 0.6
  const PerLeg<double> p = leg_phases(0.1, rel);
  EXPECT_NEAR(p[0], 0.1, 1e-15);
  EXPECT_NEAR(p[1], 0.6, 1e-15);
}

TEST(LegPhase, AdvanceBodyPhase) {
  // dt / period: 0.01 / 2 = 0.005 per tick
  EXPECT_NEAR(advance_body_phase(0.0, 0.01, 2.0), 0.005, 1e-15);
  EXPECT_NEAR(advance_body_phase(0.998, 0.01, 2.0), 0.003, 1e-12);  // wraps
  // negative (backward) period runs the phase backwards
  EXPECT_NEAR(advance_body_phase(0.1, 0.01, -2.0), 0.095, 1e-15);
  EXPECT_NEAR(advance_body_phase(0.002, 0.01, -2.0), 0.997, 1e-12);
  // LONG_TIME: essentially standing
  EXPECT_NEAR(advance_body_phase(0.3, 0.01, 1000000.0), 0.3 + 1e-8, 1e-15);
  // 400 ticks of 0.005 = 2 full cycles: back at 0 (mod 1)
  double bp = 0.0;
  for (int k = 0; k < 400; ++k) bp = advance_body_phase(bp, 0.01, 2.0);
  EXPECT_LT(std::min(bp, 1.0 - bp), 1e-12);
}

TEST(LegPhase, SubPhaseForward) {
  const double T = 2.0;
  // support below beta; transfer phase (phase - 0.5)/0.5 < 0 there
  SubPhaseOf s = sub_phase_of(0.0, T);
  EXPECT_EQ(s.sub, SubPhase::Support);
  EXPECT_EQ(s.transfer_phase, -1.0);
  EXPECT_EQ(sub_phase_of(0.4999, T).sub, SubPhase::Support);
  // exactly beta: lift-off starts (transfer phase 0)
  s = sub_phase_of(0.5, T);
  EXPECT_EQ(s.sub, SubPhase::Liftoff);
  EXPECT_EQ(s.transfer_phase, 0.0);
  s = sub_phase_of(0.55, T);
  EXPECT_EQ(s.sub, SubPhase::Liftoff);
  EXPECT_NEAR(s.transfer_phase, 0.1, 1e-15);
  EXPECT_EQ(sub_phase_of(0.5999, T).sub, SubPhase::Liftoff);
  // END_LIFT_PHASE boundary: phase = 0.5 + 0.2 * 0.5. The double nearest 0.6 is
  // 0.59999999999999997780, so (0.6 - 0.5)/0.5 = 0.19999999999999995559 < 0.2 (double), and the
  // literal 0.6 is still Liftoff; the first phase whose transfer phase reaches 0.2 is Transfer.
  const double p06 = 0.5 + 0.2 * 0.5;
  EXPECT_EQ(p06, 0.6);
  EXPECT_LT(sub_phase_of(p06, T).transfer_phase, 0.2);
  EXPECT_EQ(sub_phase_of(p06, T).sub, SubPhase::Liftoff);
  EXPECT_EQ(sub_phase_of(std::nextafter(0.6, 1.0), T).sub, SubPhase::Transfer);
  EXPECT_EQ(sub_phase_of(0.6000001, T).sub, SubPhase::Transfer);
  // ... the rule itself: Liftoff iff transfer phase < 0.2, Transfer iff < 0.8, on a sweep of
  // doubles around both boundaries
  for (double centre : {0.6, 0.9}) {
    double p = centre;
    for (int k = 0; k < 50; ++k) p = std::nextafter(p, 0.0);
    for (int k = 0; k < 100; ++k, p = std::nextafter(p, 1.0)) {
      const SubPhaseOf q = sub_phase_of(p, T);
      EXPECT_EQ(q.transfer_phase, (p - 0.5) / 0.5);
      const SubPhase expect = q.transfer_phase < 0.2   ? SubPhase::Liftoff
                              : q.transfer_phase < 0.8 ? SubPhase::Transfer
                                                       : SubPhase::Placement;
      EXPECT_EQ(q.sub, expect) << p;
    }
  }
  s = sub_phase_of(0.75, T);
  EXPECT_EQ(s.sub, SubPhase::Transfer);
  EXPECT_EQ(s.transfer_phase, 0.5);
  EXPECT_EQ(sub_phase_of(0.8999, T).sub, SubPhase::Transfer);
  // 0.9: (0.9 - 0.5)/0.5 = 0.8000000000000000444 >= 0.8 -> Placement
  EXPECT_EQ(sub_phase_of(0.9, T).sub, SubPhase::Placement);
  EXPECT_EQ(sub_phase_of(0.95, T).sub, SubPhase::Placement);
  EXPECT_NEAR(sub_phase_of(0.95, T).transfer_phase, 0.9, 1e-15);
  EXPECT_EQ(sub_phase_of(0.99999, T).sub, SubPhase::Placement);
}

TEST(LegPhase, SubPhaseBackward) {
  // period < 0: transfer phase (1 - phase)/(1 - beta): the swing runs from phase 1 down to beta
  const double T = -2.0;
  EXPECT_EQ(sub_phase_of(0.2, T).sub, SubPhase::Support);
  SubPhaseOf s = sub_phase_of(0.95, T);  // (1 - 0.95)/0.5 = 0.1
  EXPECT_EQ(s.sub, SubPhase::Liftoff);
  EXPECT_NEAR(s.transfer_phase, 0.1, 1e-12);
  s = sub_phase_of(0.75, T);  // 0.5
  EXPECT_EQ(s.sub, SubPhase::Transfer);
  EXPECT_EQ(s.transfer_phase, 0.5);
  s = sub_phase_of(0.55, T);  // 0.9
  EXPECT_EQ(s.sub, SubPhase::Placement);
  EXPECT_NEAR(s.transfer_phase, 0.9, 1e-12);
  // exactly beta: transfer phase (1 - 0.5)/0.5 = 1 -> end of placement
  s = sub_phase_of(0.5, T);
  EXPECT_EQ(s.sub, SubPhase::Placement);
  EXPECT_EQ(s.transfer_phase, 1.0);
  // forward and backward readings mirror each other: tp_b(phase) = 1 - tp_f(phase)
  for (double p = 0.5; p < 1.0; p += 0.01) {
    EXPECT_NEAR(sub_phase_of(p, T).transfer_phase, 1.0 - sub_phase_of(p, 2.0).transfer_phase, 1e-12);
  }
}

TEST(LegPhase, OtherBeta) {
  // beta 0.75: support below 0.75; transfer phase (phase - 0.75)/0.25
  EXPECT_EQ(sub_phase_of(0.7, 2.0, 0.75).sub, SubPhase::Support);
  const SubPhaseOf s = sub_phase_of(0.875, 2.0, 0.75);
  EXPECT_EQ(s.sub, SubPhase::Transfer);
  EXPECT_EQ(s.transfer_phase, 0.5);
}

}  // namespace
}  // namespace asv
