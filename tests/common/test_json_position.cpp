// json_position (asv/json_position.hpp): lines of fields and positions of syntax errors.
#include "asv/json_position.hpp"

#include <gtest/gtest.h>

#include <string>

namespace {

namespace jp = asv::json_position;

TEST(JsonPosition, RecordsTheLineOfEveryKeyAndElement) {
  const std::string text =
      "{\n"
      "  \"dt\": 0.01,\n"
      "  \"commands\": [\n"
      "    {\"t\": 0, \"vx\": 0.5},\n"
      "    {\"t\": 1,\n"
      "     \"two words\": true}\n"
      "  ],\n"
      "  \"nested\": {\"a\": {\"b\": [1,\n"
      "    2]}}\n"
      "}\n";
  const jp::LocatedJson j = jp::parse(text, "x.json");
  ASSERT_TRUE(j.error.empty()) << j.error;
  EXPECT_EQ(j.lines.at(""), 1);
  EXPECT_EQ(j.lines.at("dt"), 2);
  EXPECT_EQ(j.lines.at("commands"), 3);
  EXPECT_EQ(j.lines.at("commands[0]"), 4);
  EXPECT_EQ(j.lines.at("commands[0].vx"), 4);
  EXPECT_EQ(j.lines.at("commands[1]"), 5);
  EXPECT_EQ(j.lines.at("commands[1].t"), 5);
  EXPECT_EQ(j.lines.at("commands[1][\"two words\"]"), 6);
  EXPECT_EQ(j.lines.at("nested.a.b[0]"), 8);
  EXPECT_EQ(j.lines.at("nested.a.b[1]"), 9);
  // the document keeps the file's key order
  ASSERT_TRUE(j.root.is_object());
  EXPECT_EQ(j.root.begin().key(), "dt");
  EXPECT_EQ(j.root["commands"][1]["two words"], true);
}

TEST(JsonPosition, LineForFallsBackToTheEnclosingField) {
  const std::string text = "{\n  \"commands\": [\n    {\"t\": 0}\n  ]\n}";
  const jp::LocatedJson j = jp::parse(text, "x.json");
  ASSERT_TRUE(j.error.empty()) << j.error;
  EXPECT_EQ(jp::line_for(j.lines, "commands[0].t"), 3);
  EXPECT_EQ(jp::line_for(j.lines, "commands[0].vx"), 3);  // missing: its object's line
  EXPECT_EQ(jp::line_for(j.lines, "commands[7][\"x y\"]"), 2);
  EXPECT_EQ(jp::line_for(j.lines, "gait"), 1);  // the root
  EXPECT_EQ(jp::line_for({}, "gait"), 0);
}

TEST(JsonPosition, SyntaxErrorsNameLineColumnAndAHint) {
  auto error_of = [](const std::string& text) { return jp::parse(text, "f.json").error; };
  EXPECT_EQ(error_of("{\n  \"a\": 1,\n}"),
            "f.json:3:1: syntax error: while parsing object key - unexpected '}'; expected string literal "
            "(JSON allows no ',' after the last member or element)");
  const std::string nan = error_of("{\"a\": NaN}");
  EXPECT_EQ(nan.rfind("f.json:1:7: syntax error: ", 0), 0u) << nan;
  EXPECT_NE(nan.find("(JSON has no NaN or Infinity: every number must be finite)"), std::string::npos) << nan;
  const std::string comment = error_of("{\n  // remark\n  \"a\": 1}");
  EXPECT_EQ(comment.rfind("f.json:2:3: syntax error: ", 0), 0u) << comment;
  EXPECT_NE(comment.find("(JSON has no comments: put remarks in \"description\")"), std::string::npos) << comment;
  const std::string comma = error_of("{\"a\": 1\n \"b\": 2}");
  EXPECT_EQ(comma.rfind("f.json:2:4: syntax error: ", 0), 0u) << comma;  // the lexer stops after "b"
  EXPECT_NE(comma.find("(is a ',' missing before it?)"), std::string::npos) << comma;
  EXPECT_EQ(error_of(""),
            "f.json:1:1: syntax error: while parsing value - unexpected end of input; expected '[', '{', or a literal");
}

TEST(JsonPosition, DuplicateKeysAndOverflowingNumbersAreErrors) {
  EXPECT_EQ(jp::parse("{\n \"a\": 1,\n \"a\": 2}", "f.json").error,
            "f.json:3: a: duplicate key (first at line 2); each key may appear once in an object");
  EXPECT_EQ(jp::parse("{\"x\": [1,\n  1e999]}", "f.json").error,
            "f.json:2:3: x[1]: number 1e999 is out of range (it overflows a double to infinity); numbers must be "
            "finite");
  EXPECT_EQ(jp::parse("-1e999", "f.json").error.rfind("f.json:1:1: top level: number -1e999 is out of range", 0), 0u);
}

TEST(JsonPosition, PathsAndPositions) {
  EXPECT_EQ(jp::member_path("", "dt"), "dt");
  EXPECT_EQ(jp::member_path("commands[0]", "vx"), "commands[0].vx");
  EXPECT_EQ(jp::member_path("", "two words"), "[\"two words\"]");
  EXPECT_EQ(jp::member_path("a", "q\"uote"), "a[\"q\\\"uote\"]");
  EXPECT_EQ(jp::element_path("commands", 2), "commands[2]");
  const std::string t = "ab\ncd\n\nx";
  EXPECT_EQ(jp::line_of(t, 0), 1);
  EXPECT_EQ(jp::column_of(t, 0), 1);
  EXPECT_EQ(jp::line_of(t, 4), 2);
  EXPECT_EQ(jp::column_of(t, 4), 2);
  EXPECT_EQ(jp::line_of(t, 7), 4);
  EXPECT_EQ(jp::column_of(t, 7), 1);
  EXPECT_EQ(jp::line_of(t, 999), 4);  // clamped to the end
}

TEST(JsonPosition, DescribeNamesTypeAndValue) {
  using jp::ojson;
  EXPECT_EQ(jp::describe(ojson("fast")), "a string \"fast\"");
  EXPECT_EQ(jp::describe(ojson(3)), "a number 3");
  EXPECT_EQ(jp::describe(ojson(100)), "a number 100");
  EXPECT_EQ(jp::describe(ojson(0.25)), "a number 0.25");
  EXPECT_EQ(jp::describe(ojson(true)), "a boolean true");
  EXPECT_EQ(jp::describe(ojson(nullptr)), "null");
  EXPECT_EQ(jp::describe(ojson::array()), "an array");
  EXPECT_EQ(jp::describe(ojson::object()), "an object");
  EXPECT_EQ(jp::describe(ojson(std::string(60, 'x'))), "a string \"" + std::string(36, 'x') + "...");
}

}  // namespace
