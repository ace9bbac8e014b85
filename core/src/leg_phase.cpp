// leg_phase.c, init.c (relative phases), toolbox.c (modulus_one), ft_traj.c (transfer phase).
#include "asv/leg_phase.hpp"

#include <cmath>

namespace asv {

double modulus_one(double v) {
  if (!std::isfinite(v)) return 0.0;
  if (v >= 1.0 || v < 0.0) {
    // the listing loops `-= 1` / `+= 1`; floor gives the same value for the small steps of a tick
    v -= std::floor(v);
    if (v >= 1.0) v -= 1.0;
  }
  return v;
}

PerLeg<double> relative_phases(double beta) {
  return {0.0, 0.5, beta, beta - 0.5, 2.0 * beta - 1.0, modulus_one(2.0 * beta - 0.5)};
}

double advance_body_phase(double body_phase, double dt, double period) { return modulus_one(body_phase + dt / period); }

PerLeg<double> leg_phases(double body_phase, const PerLeg<double>& rel) {
  PerLeg<double> p{};
  for (int i = 0; i < kNumLegs; ++i) p[i] = modulus_one(body_phase - rel[i]);
  return p;
}

SubPhaseOf sub_phase_of(double phase, double period, double beta) {
  using thesis::kBeginPlacePhase;
  using thesis::kEndLiftPhase;
  if (phase < beta) return {SubPhase::Support, (phase - beta) / (1.0 - beta)};
  const double tp = period < 0.0 ? (1.0 - phase) / (1.0 - beta) : (phase - beta) / (1.0 - beta);
  if (tp < kEndLiftPhase) return {SubPhase::Liftoff, tp};
  if (tp < kBeginPlacePhase) return {SubPhase::Transfer, tp};
  return {SubPhase::Placement, tp};
}

}  // namespace asv
