// Table 2.1 (chapter II.B.2) by construction, and the creep gait's relative phases (docs/creep.md).
#include "asv/placing_sequence.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "asv/leg_phase.hpp"

namespace asv {

namespace {
// the orders of each tripod in the table's order
constexpr std::array<std::array<int, 3>, 2> kTripod1Orders{{{1, 4, 5}, {1, 5, 4}}};
constexpr std::array<std::array<int, 3>, 6> kTripod2Orders{
    {{2, 3, 6}, {2, 6, 3}, {3, 2, 6}, {3, 6, 2}, {6, 2, 3}, {6, 3, 2}}};
}  // namespace

std::array<int, 3> PlacingSequence::group1() const {
  // the tripod-1 legs after the inserted group come first in the cycle
  std::array<int, 3> g{};
  for (int k = 0; k < 3; ++k) g[k] = tripod1[(k + position) % 3];
  return g;
}

std::string PlacingSequence::digits() const {
  std::string s;
  for (int leg : order) s += static_cast<char>('0' + leg);
  return s;
}

PlacingSequence placing_sequence(int number) {
  if (number < 1 || number > kPlacingSequenceCount)
    throw std::out_of_range("placing sequence " + std::to_string(number) + " is not 1..36 (Table 2.1)");
  const int n = number - 1;
  PlacingSequence s;
  s.number = number;
  s.position = n / 12 + 1;
  s.tripod1 = kTripod1Orders[(n / 6) % 2];
  s.tripod2 = kTripod2Orders[n % 6];
  // leg 1 (the reference) first; the alternate group after the position-th leg of tripod 1
  int j = 0;
  for (int k = 0; k < 3; ++k) {
    s.order[j++] = s.tripod1[k];
    if (k + 1 == s.position)
      for (int leg : s.tripod2) s.order[j++] = leg;
  }
  return s;
}

void check_creep_gait(const CreepGait& g) {
  if (g.sequence < 1 || g.sequence > kPlacingSequenceCount)
    throw std::invalid_argument("creep sequence " + std::to_string(g.sequence) +
                                " is not a placing sequence of Table 2.1 (1..36)");
  if (!(g.placing_offset >= 0.0 && g.placing_offset < kMaxPlacingOffset))
    throw std::invalid_argument("creep placing offset " + std::to_string(g.placing_offset) +
                                " is not in [0, 0.1) (a fraction of the cycle)");
}

PerLeg<double> creep_relative_phases(const CreepGait& g) {
  const PlacingSequence s = placing_sequence(g.sequence);
  const double eps = g.placing_offset;
  PerLeg<double> rel{};
  const std::array<int, 3> g1 = s.group1(), g2 = s.group2();
  for (int k = 0; k < 3; ++k) {
    // k eps - eps rather than (k - 1) eps: +0.0 (not -0.0) for the first leg when eps = 0
    const double offset = static_cast<double>(k) * eps - eps;
    rel[g1[k] - 1] = offset;
    rel[g2[k] - 1] = 0.5 + offset;
  }
  return rel;
}

PerLeg<double> gait_relative_phases(Gait gait, double beta, const CreepGait& creep) {
  return gait == Gait::Creep ? creep_relative_phases(creep) : relative_phases(beta);
}

double keep_sub_phase_ends(double period, const PerLeg<double>& last_phase, double last_period, double dt,
                           double beta) {
  if ((period < 0.0) != (last_period < 0.0)) return period;
  constexpr double kShort = 1e-3;  // of the step to the end: the leg's time left is then 1e-3 dt, its last increment
  constexpr std::array<double, 3> kEnds{thesis::kEndLiftPhase, thesis::kBeginPlacePhase, 1.0};
  double floor = 0.0;
  for (int i = 0; i < kNumLegs; ++i) {
    const SubPhaseOf sp = sub_phase_of(last_phase[i], last_period, beta);
    if (sp.sub == SubPhase::Support) continue;
    const double tp = sp.transfer_phase;
    const double end = *std::find_if(kEnds.begin(), kEnds.end() - 1, [&](double e) { return tp < e; });
    const double left = (1.0 - beta) * std::abs(last_period) * (end - tp);  // as ft_traj.c reckoned it last tick
    // it took its last increment, or one that left less than a billionth of the way (dt / left rounded below 1)
    if (left <= dt * (1.0 + 1e-9)) continue;
    // this tick the transfer phase advances by dt / ((1 - beta) |T|): keep it short of the end
    floor = std::max(floor, dt / ((1.0 - beta) * (end - tp) * (1.0 - kShort)));
  }
  return std::abs(period) >= floor ? period : std::copysign(floor, period);
}

}  // namespace asv
