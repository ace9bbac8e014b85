// Where a value stands in a JSON text, for error messages: one pass of nlohmann's SAX parser builds
// the document (keys in file order) and records the line of every key and array element by its field
// path ("dt", "commands[2].vx", odd keys quoted: commands[0]["two words"]); a syntax error names
// line and column, with a hint for the usual mistakes (comments, NaN, a trailing ','). The scenario
// files use it (docs/scenarios.md); any JSON input file may.
#pragma once

#include <cstddef>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

namespace asv::json_position {

using ojson = nlohmann::ordered_json;  // keeps the file's key order, so errors come in file order

struct LocatedJson {
  ojson root;
  // field path -> line (1-based) of its key (members) or of its first byte (elements, the root)
  std::map<std::string, int> lines;
  // empty when the text parsed; else "FILE:LINE[:COLUMN]: what is wrong" (the first problem only:
  // a syntax error, a duplicate key, a number that overflows a double)
  std::string error;
};

// Parses `text`, the content of `file` (used in messages only).
LocatedJson parse(const std::string& text, const std::string& file);

// The line of `field`, else of the nearest enclosing field that has one (a missing key: its
// object); 0 when none has.
int line_for(const std::map<std::string, int>& lines, std::string field);

// Field paths: member_path("commands[0]", "vx") == "commands[0].vx", member_path("", "two words")
// == "[\"two words\"]"; element_path("commands", 2) == "commands[2]".
std::string member_path(const std::string& parent, const std::string& key);
std::string element_path(const std::string& parent, std::size_t i);

// Line and column (1-based) of the byte at index i of text (clamped to its end).
int line_of(const std::string& text, std::size_t i);
int column_of(const std::string& text, std::size_t i);

// "an object", "an array", "a string", "a boolean", "null", "a number".
const char* type_name(const ojson& v);
// The type with the value of a primitive: "a string \"fast\"", "a number 3", "null" (cut at 40
// characters); numbers in the form of asv/number_text.hpp.
std::string describe(const ojson& v);

}  // namespace asv::json_position
