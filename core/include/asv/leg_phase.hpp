// Leg phases (leg_phase.c, init.c, toolbox.c): a body phase advanced by dt/period, and each
// leg's phase relative to it, giving two tripods (1,4,5) and (2,3,6) half a period apart.
#pragma once

#include "asv/types.hpp"

namespace asv {

// toolbox.c modulus_one: into [0, 1)
double modulus_one(double v);

// init.c: rel = {0, 0.5, beta, beta-0.5, 2 beta-1, mod1(2 beta-0.5)}, as written in the listing
// (the legs' phase is body_phase - rel)
PerLeg<double> relative_phases(double beta = thesis::kBeta);

// leg_phase.c
double advance_body_phase(double body_phase, double dt, double period);
PerLeg<double> leg_phases(double body_phase, const PerLeg<double>& rel);

// ft_traj.c: which sub-phase a leg is in, and its transfer phase (0 at lift-off, 1 at touchdown).
// Support while phase < beta; the transfer phase runs (phase-beta)/(1-beta) forwards, or
// (1-phase)/(1-beta) when the period is negative (backward wave direction).
struct SubPhaseOf {
  SubPhase sub;
  double transfer_phase;  // < 0 in support
};
SubPhaseOf sub_phase_of(double phase, double period, double beta = thesis::kBeta);

}  // namespace asv
