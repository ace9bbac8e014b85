// Table 2.1 (chapter II.B.2) by construction, and the creep gait's relative phases (docs/creep.md).
#include "asv/placing_sequence.hpp"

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

}  // namespace asv
