// Tests for placing_sequence.{hpp,cpp}: Table 2.1 (chapter II.B.2) by construction against a transcription of
// the table as printed, and the creep gait's relative phases (docs/creep.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <set>
#include <stdexcept>
#include <string>

#include "asv/leg_phase.hpp"
#include "asv/placing_sequence.hpp"

namespace asv {
namespace {

// Table 2.1 as printed: gait number, placing sequence, tripod-2 insertion position, tripod-1 and tripod-2
// subsequences. The printed gait number of the 29th row is 39 (docs/creep.md).
struct PrintedRow {
  int number;
  const char* sequence;
  int position;
  const char* tripod1;
  const char* tripod2;
};
const PrintedRow kPrinted[] = {
    {1, "123645", 1, "145", "236"},  {2, "126345", 1, "145", "263"},  {3, "132645", 1, "145", "326"},
    {4, "136245", 1, "145", "362"},  {5, "162345", 1, "145", "623"},  {6, "163245", 1, "145", "632"},
    {7, "123654", 1, "154", "236"},  {8, "126354", 1, "154", "263"},  {9, "132654", 1, "154", "326"},
    {10, "136254", 1, "154", "362"}, {11, "162354", 1, "154", "623"}, {12, "163254", 1, "154", "632"},
    {13, "142365", 2, "145", "236"}, {14, "142635", 2, "145", "263"}, {15, "143265", 2, "145", "326"},
    {16, "143625", 2, "145", "362"}, {17, "146235", 2, "145", "623"}, {18, "146325", 2, "145", "632"},
    {19, "152364", 2, "154", "236"}, {20, "152634", 2, "154", "263"}, {21, "153264", 2, "154", "326"},
    {22, "153624", 2, "154", "362"}, {23, "156234", 2, "154", "623"}, {24, "156324", 2, "154", "632"},
    {25, "145236", 3, "145", "236"}, {26, "145263", 3, "145", "263"}, {27, "145326", 3, "145", "326"},
    {28, "145362", 3, "145", "362"}, {39, "145623", 3, "145", "623"}, {30, "145632", 3, "145", "632"},
    {31, "154236", 3, "154", "236"}, {32, "154263", 3, "154", "263"}, {33, "154326", 3, "154", "326"},
    {34, "154362", 3, "154", "362"}, {35, "154623", 3, "154", "623"}, {36, "154632", 3, "154", "632"},
};

std::string digits3(const std::array<int, 3>& a) {
  std::string s;
  for (int leg : a) s += static_cast<char>('0' + leg);
  return s;
}

TEST(PlacingSequence, MatchesTable21AsPrintedExceptOneGaitNumber) {
  static_assert(sizeof kPrinted / sizeof kPrinted[0] == kPlacingSequenceCount);
  int differing = 0;
  for (int row = 0; row < kPlacingSequenceCount; ++row) {
    const PrintedRow& p = kPrinted[row];
    const PlacingSequence s = placing_sequence(row + 1);  // the rows are in the order of construction
    EXPECT_EQ(s.digits(), p.sequence) << "row " << row + 1;
    EXPECT_EQ(s.position, p.position) << "row " << row + 1;
    EXPECT_EQ(digits3(s.tripod1), p.tripod1) << "row " << row + 1;
    EXPECT_EQ(digits3(s.tripod2), p.tripod2) << "row " << row + 1;
    if (s.number != p.number) {
      ++differing;
      // the one misprint: row 29 is numbered 39 (a number the table cannot have: it has 36 rows, and 29 is
      // missing between 28 and 30)
      EXPECT_EQ(row + 1, 29);
      EXPECT_EQ(s.number, 29);
      EXPECT_EQ(p.number, 39);
    }
  }
  EXPECT_EQ(differing, 1);
}

TEST(PlacingSequence, ThirtySixDistinctTripodCreepingSequences) {
  std::set<std::string> seen;
  for (int n = 1; n <= kPlacingSequenceCount; ++n) {
    const PlacingSequence s = placing_sequence(n);
    EXPECT_EQ(s.number, n);
    EXPECT_EQ(s.order[0], 1);  // leg 1 is the reference
    std::array<int, 6> sorted = s.order;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(sorted, (std::array<int, 6>{1, 2, 3, 4, 5, 6}));
    seen.insert(s.digits());
    // taken cyclically the sequence places the legs in alternating groups of three: (1 4 5) and (2 3 6)
    const std::string twice = s.digits() + s.digits();
    const std::string g1 = digits3(s.group1()), g2 = digits3(s.group2());
    EXPECT_NE(twice.find(g2 + g1), std::string::npos) << s.digits();
    const std::array<int, 3> group1 = s.group1();
    EXPECT_EQ(std::set<int>(group1.begin(), group1.end()), (std::set<int>{1, 4, 5}));
  }
  EXPECT_EQ(seen.size(), 36u);
  EXPECT_EQ(digits3(placing_sequence(1).group1()), "451");   // 123645 123645: 45|1 then 236
  EXPECT_EQ(digits3(placing_sequence(13).group1()), "514");  // 142365: 5|14 then 236
  EXPECT_EQ(digits3(placing_sequence(25).group1()), "145");
  EXPECT_THROW(placing_sequence(0), std::out_of_range);
  EXPECT_THROW(placing_sequence(37), std::out_of_range);
}

TEST(CreepPhases, ZeroOffsetIsTheTripodGaitBitForBit) {
  const PerLeg<double> tripod = relative_phases();
  for (int n = 1; n <= kPlacingSequenceCount; ++n) {
    const PerLeg<double> rel = creep_relative_phases(CreepGait{n, 0.0});
    // the same bits (not only equal values: +0.0, never -0.0)
    EXPECT_EQ(std::memcmp(rel.data(), tripod.data(), sizeof rel), 0) << "sequence " << n;
    EXPECT_EQ(gait_relative_phases(Gait::Creep, 0.5, CreepGait{n, 0.0}), tripod);
  }
  EXPECT_EQ(gait_relative_phases(Gait::Ftl, 0.5, CreepGait{7, 0.05}), tripod);
}

// The touchdowns (phase wraps 1 -> 0) over one cycle of body phase, in time order.
std::string touchdown_order(const PerLeg<double>& rel, double start) {
  std::string order;
  const int steps = 100000;
  PerLeg<double> prev = leg_phases(start, rel);
  for (int k = 1; k <= steps; ++k) {
    const PerLeg<double> ph = leg_phases(modulus_one(start + static_cast<double>(k) / steps), rel);
    for (int i = 0; i < kNumLegs; ++i)
      if (ph[i] < prev[i]) order += static_cast<char>('1' + i);
    prev = ph;
  }
  return order;
}

TEST(CreepPhases, PlacementsInTheSequencesOrderHalfACycleApart) {
  const double eps = 0.04;
  for (int n = 1; n <= kPlacingSequenceCount; ++n) {
    const PlacingSequence s = placing_sequence(n);
    const PerLeg<double> rel = creep_relative_phases(CreepGait{n, eps});
    const std::array<int, 3> g1 = s.group1(), g2 = s.group2();
    for (int k = 0; k < 3; ++k) {
      // successive placements eps apart; group 2's k-th leg half a cycle after group 1's
      EXPECT_NEAR(rel[g1[k] - 1], (k - 1) * eps, 1e-15);
      EXPECT_NEAR(rel[g2[k] - 1] - rel[g1[k] - 1], 0.5, 1e-15);
    }
    // over a cycle from just after group 1's last touchdown the legs come down in the sequence's cyclic order,
    // starting with group 2
    const std::string order = touchdown_order(rel, 2 * eps + 0.01);
    const std::string twice = s.digits() + s.digits();
    EXPECT_EQ(order.size(), 6u);
    EXPECT_NE(twice.find(order), std::string::npos) << "sequence " << n << ": " << order;
    EXPECT_EQ(order.substr(0, 3), digits3(g2));
    // duty factor 0.5: three legs in support at any phase away from the events
    for (double bp = 0.003; bp < 1.0; bp += 0.01) {
      const PerLeg<double> ph = leg_phases(bp, rel);
      EXPECT_EQ(std::count_if(ph.begin(), ph.end(), [](double p) { return p < 0.5; }), 3);
    }
  }
}

TEST(CreepPhases, StartIsAStateOfTheGaitBelowTheOffsetLimit) {
  // init.c's start (six feet down): every leg in support, lift-off or placement at body phase 0
  for (double eps : {0.0, 0.02, 0.05, 0.0999}) {
    const PerLeg<double> ph = leg_phases(0.0, creep_relative_phases(CreepGait{25, eps}));
    for (double p : ph) EXPECT_NE(sub_phase_of(p, 1.0).sub, SubPhase::Transfer) << "eps " << eps;
  }
  // beyond the limit (eps = 0.12, refused by check_creep_gait) leg 2 would start in mid-transfer
  const PerLeg<double> ph = leg_phases(0.0, creep_relative_phases(CreepGait{25, 0.12}));
  EXPECT_EQ(sub_phase_of(ph[1], 1.0).sub, SubPhase::Transfer);
  EXPECT_DOUBLE_EQ(kMaxPlacingOffset, 0.1);
}

TEST(CreepPhases, RefusesWhatIsNotAccepted) {
  EXPECT_NO_THROW(check_creep_gait(CreepGait{1, 0.0}));
  EXPECT_NO_THROW(check_creep_gait(CreepGait{36, 0.099}));
  EXPECT_THROW(check_creep_gait(CreepGait{0, 0.0}), std::invalid_argument);
  EXPECT_THROW(check_creep_gait(CreepGait{37, 0.0}), std::invalid_argument);
  EXPECT_THROW(check_creep_gait(CreepGait{1, -0.01}), std::invalid_argument);
  EXPECT_THROW(check_creep_gait(CreepGait{1, 0.1}), std::invalid_argument);
  try {
    check_creep_gait(CreepGait{1, 0.25});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("[0, 0.1)"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace asv
