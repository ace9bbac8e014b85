// number_text / append_number (asv/number_text.hpp): the one text form of a double.
#include "asv/number_text.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

namespace {

using asv::number_text;

TEST(NumberText, ShortestFormThatReadsBackAsTheSameDouble) {
  EXPECT_EQ(number_text(0.5), "0.5");
  EXPECT_EQ(number_text(2.0), "2");
  EXPECT_EQ(number_text(-3.0), "-3");
  EXPECT_EQ(number_text(0.01), "0.01");
  EXPECT_EQ(number_text(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(number_text(2.0000000000000004), "2.0000000000000004");
  EXPECT_EQ(number_text(3 * 0.01), "0.03");
  EXPECT_EQ(number_text(0.0), "0");
  EXPECT_EQ(number_text(-0.0), "-0");
  // whole numbers stay whole (the former "%.*g" loops wrote 100 as "1e+02")
  EXPECT_EQ(number_text(10.0), "10");
  EXPECT_EQ(number_text(100.0), "100");
  EXPECT_EQ(number_text(20000.0), "20000");
  // exponent form where it is shorter
  EXPECT_EQ(number_text(1e300), "1e+300");
  EXPECT_EQ(number_text(1e-5), "1e-05");
  EXPECT_EQ(number_text(1e21), "1e+21");
  EXPECT_EQ(number_text(std::numeric_limits<double>::denorm_min()), "5e-324");
  EXPECT_EQ(number_text(-std::numeric_limits<double>::min()), "-2.2250738585072014e-308");
  EXPECT_EQ(number_text(std::numeric_limits<double>::max()), "1.7976931348623157e+308");
}

TEST(NumberText, NonFiniteValuesAreWords) {
  EXPECT_EQ(number_text(INFINITY), "inf");
  EXPECT_EQ(number_text(-INFINITY), "-inf");
  EXPECT_EQ(number_text(std::nan("")), "nan");
}

TEST(NumberText, EveryTextReadsBackExactly) {
  // a deterministic spread over magnitudes and mantissas
  double v = 1.2345678901234567e-12;
  for (int i = 0; i < 2000; ++i) {
    const std::string s = number_text(v);
    EXPECT_EQ(std::strtod(s.c_str(), nullptr), v) << s;
    EXPECT_EQ(number_text(-v), "-" + s);
    v = v * 1.0371 + 1e-13 * i;
  }
}

TEST(NumberText, AppendAddsToTheEnd) {
  std::string row = "t";
  asv::append_number(row, 0.25);
  row += ',';
  asv::append_number(row, -INFINITY);
  EXPECT_EQ(row, "t0.25,-inf");
}

}  // namespace
