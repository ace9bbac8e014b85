// The scenario tests' helpers (tests/common/test_scenario.cpp, test_terrain_scenario.cpp): the
// message of the ScenarioError a text throws, and a check that a message names what it must.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "asv/scenario.hpp"

namespace asv {

// The message of the ScenarioError that parsing `text` as `path` throws ("" and a test failure if none).
inline std::string error_of(const std::string& text, const std::string& path = "scenarios/x.json") {
  try {
    parse_scenario(text, path);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no ScenarioError for:\n" << text;
  return "";
}

}  // namespace asv

#define EXPECT_HAS(haystack, needle)                               \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) \
      << "message: " << (haystack) << "\nexpected to contain: " << (needle)
