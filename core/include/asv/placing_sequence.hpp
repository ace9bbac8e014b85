// The tripod creeping gaits of the thesis's chapter II.B.2 (Table 2.1) and their leg phases
// (docs/creep.md). Leg 1 is the reference; the tripod (1 4 5) is placed as 1 4 5 or 1 5 4, the
// alternate tripod (2 3 6) in any of its six orders, inserted after the first, second or third leg
// of the first: 2 x 6 x 3 = 36 nonsingular placing sequences, numbered as the table numbers them.
#pragma once

#include <array>
#include <string>

#include "asv/types.hpp"

namespace asv {

constexpr int kPlacingSequenceCount = 36;

struct PlacingSequence {
  int number = 0;                // 1..36, the table's gait number
  std::array<int, 6> order{};    // the legs in placing order, as the table prints them (leg 1 first)
  int position = 0;              // 1..3: where the alternate tripod (2 3 6) is inserted
  std::array<int, 3> tripod1{};  // the subsequence of (1 4 5): 1 4 5 or 1 5 4
  std::array<int, 3> tripod2{};  // the subsequence of (2 3 6), one of its six orders
  // The placing order within each tripod group, taken cyclically from the leg after the other group
  // (sequence 1, 123645, is (4 5 1) and (2 3 6): 123645 123645 places 45|1 then 236).
  std::array<int, 3> group1() const;
  std::array<int, 3> group2() const { return tripod2; }
  std::string digits() const;  // "123645"
};

// Sequence `number` (1..36) by construction: positions 1..3 outermost, then 145 before 154, then
// the orders of (2 3 6) in lexicographic order 236 263 326 362 623 632. Throws std::out_of_range.
PlacingSequence placing_sequence(int number);

// The creep gait's parameters (scenario keys "sequence" and "placing_offset", docs/creep.md).
struct CreepGait {
  int sequence = 25;            // 1..36 (25: 145236, both tripods in leg order)
  double placing_offset = 0.0;  // epsilon: phase between successive placements in a group [cycle]
};

// The accepted placing offsets: 0 <= epsilon < kMaxPlacingOffset. The start of a run (init.c: six
// feet on the ground at the tripod swap, body phase 0) is a state of the gait only when every leg is in
// support, lift-off or placement there; the first leg of group 2 is then epsilon into its transfer, at
// transfer phase epsilon / (1 - BETA), so epsilon < END_LIFT_PHASE (1 - BETA) = 0.1 (docs/creep.md).
constexpr double kMaxPlacingOffset = thesis::kEndLiftPhase * (1.0 - thesis::kBeta);

// Throws std::invalid_argument naming the value and the accepted range when the sequence is not
// 1..36 or the placing offset not in [0, kMaxPlacingOffset).
void check_creep_gait(const CreepGait& g);

// Relative phases (the legs' phase is body_phase - rel, leg_phase.c) of a creep gait: the k-th leg
// (k = 0, 1, 2) of group 1 has rel = k eps - eps, of group 2 rel = 0.5 + k eps - eps, so each
// leg's duty factor stays 0.5 and group 2's k-th leg is placed half a cycle after group 1's. With
// eps = 0 these are exactly relative_phases(0.5) of the tripod (FTL) gait, bit for bit.
PerLeg<double> creep_relative_phases(const CreepGait& g);

// The relative phases a gait walks with: relative_phases(beta) for wave and FTL, the creep
// phases for creep.
PerLeg<double> gait_relative_phases(Gait gait, double beta, const CreepGait& creep);

// The creep gait's sub-phase ends (docs/creep.md "Sub-phases cut short"). ft_traj.c moves a foot in the air by
// dt / (the time left in its sub-phase) and puts it on its target in the tick whose time left is at most dt, the
// time left reckoned with the period then in force. When the period falls from one tick to the next the phase can
// jump past the end of a sub-phase without that tick, and the foot is left short: a placement in the air (the leg
// "supports" above the ground), a transfer short of its foothold. The listing's period law falls so in the creep
// gait at every first touchdown of a group. Given this tick's signed period `period` and the last tick's leg
// phases and signed period, returns `period` lengthened (sign kept) just so far that no leg in the air passes the
// end of its sub-phase (END_LIFT_PHASE, BEGIN_PLACE_PHASE, touchdown) unless it took that last increment in the
// last tick; it then stops a thousandth of its step short of that end and takes it now. A change of the sign (the
// wave direction) is returned unchanged.
double keep_sub_phase_ends(double period, const PerLeg<double>& last_phase, double last_period, double dt,
                           double beta = thesis::kBeta);

}  // namespace asv
