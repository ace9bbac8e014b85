// The trace's law group (docs/trace_format.md "The law group"): its place after the base and bus groups,
// its columns, and their text; the run summary's laws' figures.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "asv/run_summary.hpp"
#include "asv/trace_writer.hpp"

namespace asv {
namespace {

int columns(const std::string& header) {
  int n = 1;
  for (char c : header) n += c == ',';
  return n;
}

TEST(LawGroup, HeaderAfterTheOtherGroups) {
  const std::string base = trace_header(false, false), bus = trace_header(true, false);
  const std::string law = trace_header(false, true), both = trace_header(true, true);
  EXPECT_EQ(columns(law), columns(base) + 8);
  EXPECT_EQ(columns(both), columns(bus) + 8);
  // the base (and the bus group) unchanged, the law group appended
  EXPECT_EQ(law.substr(0, base.size() - 1), base.substr(0, base.size() - 1));
  EXPECT_EQ(both.substr(0, bus.size() - 1), bus.substr(0, bus.size() - 1));
  const std::string tail =
      ",law_period_law,law_steering_law,law_max_excursion,law_objective,law_worst_leg,law_yaw_offset,"
      "law_predicted_margin,law_target_period\n";
  EXPECT_EQ(both.substr(both.size() - tail.size()), tail);
}

TEST(LawGroup, RowText) {
  law_state_t l{};
  l.period_law = law_state_t::PERIOD_LISTING;
  l.steering_law = law_state_t::STEERING_MINMAX;
  l.max_excursion = 0.5;
  l.objective = 0.75;
  l.worst_leg = 5;
  l.yaw_offset = -0.125;
  l.predicted_margin = std::nan("");
  l.target_period = std::nan("");
  std::string r;
  append_law_columns(r, l);
  EXPECT_EQ(r, ",listing,minmax,0.5,0.75,5,-0.125,nan,nan");
}

TEST(LawGroup, SummaryOnlyWithLawStates) {
  RunSummary s;
  EXPECT_EQ(s.json().find("law_"), std::string::npos);
  law_state_t a{}, b{};
  a.max_excursion = 0.2, a.objective = 0.4, a.predicted_margin = 0.12;
  b.max_excursion = 0.4, b.objective = 0.7, b.predicted_margin = 0.08;
  s.add_law(a);
  s.add_law(b);
  EXPECT_EQ(s.law_ticks, 2);
  EXPECT_DOUBLE_EQ(s.max_excursion, 0.4);
  EXPECT_DOUBLE_EQ(s.max_objective, 0.7);
  EXPECT_NEAR(s.sum_excursion / s.excursion_ticks, 0.3, 1e-15);
  EXPECT_DOUBLE_EQ(s.min_predicted_margin, 0.08);
  EXPECT_NE(s.json().find("\"law_max_excursion_m\":0.4"), std::string::npos);
}

}  // namespace
}  // namespace asv
