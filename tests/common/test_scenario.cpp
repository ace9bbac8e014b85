#include "asv/scenario.hpp"
#include "scenario_errors.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace asv {
namespace {

namespace fs = std::filesystem;

const fs::path kRepo = ASV_SOURCE_DIR;  // tests/CMakeLists.txt

// A valid wave-gait scenario with `extra` top-level members and `commands` (the inside of the array).
std::string doc(const std::string& commands = R"({"t": 0, "vx": 0.5, "vy": 0, "wz": 0})", const std::string& extra = "",
                const std::string& gait = "\"wave\"") {
  return "{\n  \"gait\": " + gait + ",\n  \"dt\": 0.01,\n  \"duration\": 1.0," + extra + "\n  \"commands\": [\n    " +
         commands + "\n  ]\n}\n";
}

// ---------- syntax ----------

TEST(ScenarioSyntax, ReportsFileLineAndColumn) {
  const std::string text = "{\n  \"gait\": \"wave\",\n  \"dt\": 0.01\n  \"duration\": 1.0\n}\n";
  const std::string e = error_of(text);
  // nlohmann reports this one at line 4, column 12 (the end of the unexpected string)
  EXPECT_EQ(e.rfind("scenarios/x.json:4:12: syntax error: ", 0), 0u) << e;
  EXPECT_HAS(e, "expected '}'");
  EXPECT_HAS(e, "is a ',' missing before it?");
}

TEST(ScenarioSyntax, TrailingComma) {
  const std::string e = error_of("{\"gait\": \"wave\",\n}");
  EXPECT_EQ(e.rfind("scenarios/x.json:2:1: syntax error: ", 0), 0u) << e;
  EXPECT_HAS(e, "(JSON allows no ',' after the last member or element)");
  EXPECT_HAS(error_of("[1, 2, ]"), "(JSON allows no ',' after the last member or element)");
}

TEST(ScenarioSyntax, EmptyFile) {
  const std::string e = error_of("");
  EXPECT_EQ(e.rfind("scenarios/x.json:1:1: syntax error: ", 0), 0u) << e;
}

TEST(ScenarioSyntax, ColumnOnALaterLine) {
  const std::string e = error_of("{\n\n   ]");
  EXPECT_EQ(e.rfind("scenarios/x.json:3:4: syntax error: ", 0), 0u) << e;
}

TEST(ScenarioSyntax, NanAndInfinityLiteralsAreSyntaxErrors) {
  std::string e = error_of(doc(R"({"t": 0, "vx": NaN, "vy": 0, "wz": 0})"));
  EXPECT_EQ(e.rfind("scenarios/x.json:6:", 0), 0u) << e;
  EXPECT_HAS(e, "syntax error");
  EXPECT_HAS(e, "JSON has no NaN or Infinity");
  e = error_of(doc(R"({"t": 0, "vx": Infinity, "vy": 0, "wz": 0})"));
  EXPECT_HAS(e, "JSON has no NaN or Infinity");
  e = error_of(doc(R"({"t": 0, "vx": -inf, "vy": 0, "wz": 0})"));
  EXPECT_HAS(e, "syntax error");
}

TEST(ScenarioSyntax, CommentsAreSyntaxErrors) {
  const std::string e = error_of("{\n  // a remark\n}");
  EXPECT_EQ(e.rfind("scenarios/x.json:2:", 0), 0u) << e;
  EXPECT_HAS(e, "JSON has no comments");
}

TEST(ScenarioSyntax, TrailingGarbage) {
  const std::string e = error_of(doc() + "x");
  EXPECT_EQ(e.rfind("scenarios/x.json:9:1: syntax error", 0), 0u) << e;
}

TEST(ScenarioSyntax, NumberOverflowNamesFieldLineAndColumn) {
  // 1e999 overflows to infinity: nlohmann reports it as out of range; we name the field
  std::string e = error_of(doc(R"({"t": 0, "vx": 1e999, "vy": 0, "wz": 0})"));
  EXPECT_EQ(e,
            "scenarios/x.json:6:20: commands[0].vx: number 1e999 is out of range (it overflows a double to "
            "infinity); numbers must be finite");
  e = error_of("{\"dt\": -1e999}");
  EXPECT_EQ(e.rfind("scenarios/x.json:1:8: dt: number -1e999 is out of range", 0), 0u) << e;
  e = error_of("{\"commands\": [1, 2e400]}");
  EXPECT_EQ(e.rfind("scenarios/x.json:1:18: commands[1]: number 2e400", 0), 0u) << e;
  e = error_of("1E+999");
  EXPECT_EQ(e.rfind("scenarios/x.json:1:1: top level: number 1E+999", 0), 0u) << e;
}

TEST(ScenarioSyntax, DuplicateKey) {
  const std::string e = error_of(doc(R"({"t": 0, "vx": 0.5, "vy": 0, "wz": 0,
    "vx": 0.7})"));
  EXPECT_EQ(e,
            "scenarios/x.json:7: commands[0].vx: duplicate key (first at line 6); each key may appear once in "
            "an object");
}

// ---------- top level ----------

TEST(ScenarioTopLevel, MustBeAnObject) {
  std::string e = error_of("[1, 2]");
  EXPECT_EQ(e.rfind("scenarios/x.json:1: top level: expected an object", 0), 0u) << e;
  EXPECT_HAS(e, "got an array");
  e = error_of("\n\"wave\"");
  EXPECT_EQ(e.rfind("scenarios/x.json:2: top level: expected an object", 0), 0u) << e;
}

TEST(ScenarioTopLevel, MissingRequiredKeys) {
  const char* keys[] = {"gait", "dt", "duration", "commands"};
  for (const char* k : keys) {
    nlohmann::json j = nlohmann::json::parse(doc());
    j.erase(k);
    const std::string e = error_of(j.dump(2));
    EXPECT_EQ(e.rfind(std::string("scenarios/x.json:1: ") + k + ": missing required key; accepted: ", 0), 0u) << e;
  }
}

TEST(ScenarioTopLevel, UnknownKeyListsTheAcceptedKeys) {
  const std::string e = error_of(doc(R"({"t": 0, "vx": 0.5, "vy": 0, "wz": 0})", "\n  \"durration\": 2,"));
  EXPECT_EQ(e,
            "scenarios/x.json:5: durration: unknown key; accepted keys: name, description, gait, sequence, "
            "placing_offset, dt, duration, "
            "working_volume, min_period, decel_factors, period_law, steering_law, steering_centroid, commands, faults, "
            "auto_restart, restart_backoff, auto_resume, leg_bus, dynamics, terrain, swing_profile, decel_law, "
            "stability, zmp_margin_min");
}

TEST(ScenarioTopLevel, OddKeysAreQuotedInThePath) {
  const std::string e = error_of("{\"two words\": 1}");
  EXPECT_EQ(e.rfind("scenarios/x.json:1: [\"two words\"]: unknown key", 0), 0u) << e;
}

TEST(ScenarioTopLevel, Gait) {
  std::string e = error_of(doc(R"({"t": 0, "vx": 0.5, "vy": 0, "wz": 0})", "", "\"trot\""));
  EXPECT_EQ(e, "scenarios/x.json:2: gait: \"trot\" is not a gait; accepted: \"wave\", \"ftl\", \"creep\"");
  e = error_of(doc(R"({"t": 0, "vx": 0.5, "vy": 0, "wz": 0})", "", "1"));
  EXPECT_EQ(e,
            "scenarios/x.json:2: gait: expected a string naming a gait (\"wave\", \"ftl\", \"creep\"), got a number 1");
  e = error_of(doc(R"({"t": 0, "vx": 0.5, "vy": 0, "wz": 0})", "", "\"Wave\""));  // case matters
  EXPECT_HAS(e, "gait: \"Wave\" is not a gait");
}

std::string with_dt(const std::string& dt) {
  return "{\"gait\": \"wave\",\n\"dt\": " + dt + ", \"duration\": 1, \"commands\": [{\"t\": 0, \"stop\": true}]}";
}

TEST(ScenarioTopLevel, Dt) {
  EXPECT_EQ(error_of(with_dt("\"0.01\"")),
            "scenarios/x.json:2: dt: expected a number (dt is the tick [s], a number > 0 and <= 0.1), got a string "
            "\"0.01\"");
  EXPECT_EQ(error_of(with_dt("0")),
            "scenarios/x.json:2: dt: 0 is not > 0; dt is the tick [s], a number > 0 and <= 0.1");
  EXPECT_HAS(error_of(with_dt("-0.01")), "dt: -0.01 is not > 0");
  EXPECT_EQ(error_of(with_dt("0.2")),
            "scenarios/x.json:2: dt: 0.2 is greater than 0.1; dt is the tick [s], a number > 0 and <= 0.1");
  EXPECT_HAS(error_of(with_dt("1")), "dt: 1 is greater than 0.1");
  EXPECT_HAS(error_of(with_dt("null")),
             "dt: expected a number (dt is the tick [s], a number > 0 and <= 0.1), got null");
  EXPECT_HAS(error_of(with_dt("true")), "got a boolean true");
  EXPECT_EQ(parse_scenario(with_dt("0.1"), "a.json").dt, 0.1);  // the bound is accepted
}

TEST(ScenarioTopLevel, Duration) {
  auto with = [](const std::string& d, const std::string& dt = "0.01") {
    return "{\"gait\": \"wave\", \"dt\": " + dt + ",\n\"duration\": " + d +
           ", \"commands\": [{\"t\": 0, \"stop\": true}]}";
  };
  EXPECT_EQ(error_of(with("0")),
            "scenarios/x.json:2: duration: 0 is not > 0; duration is the length of the run [s], a number > 0");
  EXPECT_HAS(error_of(with("-5")), "duration: -5 is not > 0");
  EXPECT_HAS(error_of(with("[20]")),
             "duration: expected a number (duration is the length of the run [s], a number > 0), got an array");
  EXPECT_HAS(error_of(with("1e300")), "duration: 1e+300 s is 1e+302 ticks of dt 0.01; at most 1e9 ticks are accepted");
  EXPECT_HAS(error_of(with("0.004")), "duration: 0.004 s is less than half a tick (dt 0.01)");
  EXPECT_EQ(parse_scenario(with("0.005"), "a.json").ticks(), 1);
}

TEST(ScenarioTopLevel, NameAndDescriptionAreStrings) {
  EXPECT_EQ(error_of(doc(R"({"t": 0, "stop": true})", "\n  \"name\": 3,")),
            "scenarios/x.json:5: name: expected a string, got a number 3");
  EXPECT_EQ(error_of(doc(R"({"t": 0, "stop": true})", "\n  \"description\": [\"a\"],")),
            "scenarios/x.json:5: description: expected a string, got an array");
}

TEST(ScenarioTopLevel, Options) {
  const std::string cmd = R"({"t": 0, "stop": true})";
  EXPECT_EQ(error_of(doc(cmd, "\n  \"working_volume\": \"partial\",")),
            "scenarios/x.json:5: working_volume: \"partial\" is not a working-volume mode; accepted: \"constrained\", "
            "\"full\"");
  EXPECT_EQ(error_of(doc(cmd, "\n  \"min_period\": 0,")),
            "scenarios/x.json:5: min_period: 0 is not > 0; min_period is the deceleration threshold [s], a number > 0");
  EXPECT_HAS(error_of(doc(cmd, "\n  \"min_period\": \"0.8\",")), "min_period: expected a number");
  EXPECT_EQ(error_of(doc(cmd, "\n  \"decel_factors\": \"prose\",")),
            "scenarios/x.json:5: decel_factors: \"prose\" is not a set of deceleration factors; accepted: \"listing\", "
            "\"text\"");
  EXPECT_EQ(error_of(doc(cmd, "\n  \"period_law\": \"improved\",")),
            "scenarios/x.json:5: period_law: \"improved\" is not a period law; accepted: \"listing\", "
            "\"stability\"");
  EXPECT_EQ(error_of(doc(cmd, "\n  \"steering_law\": \"min_excursion\",")),
            "scenarios/x.json:5: steering_law: \"min_excursion\" is not a steering law (FTL); accepted: "
            "\"centroid\", \"minmax\"");
  EXPECT_EQ(parse_scenario(doc(cmd, "\n  \"steering_law\": \"centroid\","), "x.json").steering_law,
            SteeringLaw::Centroid);
  // the laws (docs/reproduction.md "The laws"); the metadata name steering_law only when it is not centroid
  const Scenario laws =
      parse_scenario(doc(cmd, "\n  \"steering_law\": \"minmax\",\n  \"period_law\": \"stability\","), "x.json");
  EXPECT_EQ(laws.steering_law, SteeringLaw::Minmax);
  EXPECT_EQ(laws.period_law, PeriodLaw::Stability);
  EXPECT_EQ(laws.options_json().at("steering_law"), "minmax");
  EXPECT_EQ(laws.options_json().at("period_law"), "stability");
  EXPECT_FALSE(parse_scenario(doc(cmd, ""), "x.json").options_json().contains("steering_law"));
  EXPECT_HAS(
      error_of(doc(cmd, "\n  \"working_volume\": true,")),
      "working_volume: expected a string naming a working-volume mode (\"constrained\", \"full\"), got a boolean true");
}

// ---------- commands ----------

TEST(ScenarioCommands, MustBeANonEmptyArrayOfObjects) {
  std::string e = error_of("{\"gait\": \"wave\", \"dt\": 0.01, \"duration\": 1,\n\"commands\": {}}");
  EXPECT_EQ(e, "scenarios/x.json:2: commands: expected a non-empty array of command objects, got an object");
  e = error_of("{\"gait\": \"wave\", \"dt\": 0.01, \"duration\": 1,\n\"commands\": []}");
  EXPECT_EQ(e,
            "scenarios/x.json:2: commands: the array is empty; a scenario needs at least one command, the first "
            "at t = 0");
  e = error_of(doc(R"({"t": 0, "stop": true},
    42)"));
  EXPECT_EQ(
      e.rfind(
          "scenarios/x.json:7: commands[1]: expected a command object, got a number 42; a command is exactly one of: ",
          0),
      0u)
      << e;
}

TEST(ScenarioCommands, T) {
  std::string e = error_of(doc(R"({"vx": 0.5, "vy": 0, "wz": 0})"));
  EXPECT_EQ(e, "scenarios/x.json:6: commands[0]: missing \"t\"; every command needs t [s], a number >= 0");
  e = error_of(doc(R"({"t": "0", "vx": 0.5, "vy": 0, "wz": 0})"));
  EXPECT_EQ(e,
            "scenarios/x.json:6: commands[0].t: expected a number (t is the time the command starts [s], a "
            "number >= 0), got a string \"0\"");
  e = error_of(doc(R"({"t": -1, "vx": 0.5, "vy": 0, "wz": 0})"));
  EXPECT_EQ(e,
            "scenarios/x.json:6: commands[0].t: -1 is negative; t is the time the command starts [s], a number >= 0");
}

TEST(ScenarioCommands, FirstTMustBeZero) {
  const std::string e = error_of(doc(R"({"t": 0.5, "vx": 0.5, "vy": 0, "wz": 0})"));
  EXPECT_EQ(e,
            "scenarios/x.json:6: commands[0].t: 0.5 is not 0; the first command's t must be 0 (the run starts "
            "with it)");
  EXPECT_NO_THROW(parse_scenario(doc(R"({"t": 0.0, "vx": 0.5, "vy": 0, "wz": 0})"), "a.json"));
  EXPECT_NO_THROW(parse_scenario(doc(R"({"t": -0.0, "vx": 0.5, "vy": 0, "wz": 0})"), "a.json"));
}

TEST(ScenarioCommands, TMustRiseStrictly) {
  std::string e = error_of(doc(R"({"t": 0, "vx": 0.5, "vy": 0, "wz": 0},
    {"t": 1.0, "vx": 0.2, "vy": 0, "wz": 0},
    {"t": 0.5, "stop": true})"));
  EXPECT_EQ(e,
            "scenarios/x.json:8: commands[2].t: 0.5 is not greater than the previous command's t (1); t must "
            "rise strictly");
  e = error_of(doc(R"({"t": 0, "vx": 0.5, "vy": 0, "wz": 0},
    {"t": 0, "stop": true})"));
  EXPECT_EQ(e,
            "scenarios/x.json:7: commands[1].t: 0 is not greater than the previous command's t (0); t must rise "
            "strictly");
}

TEST(ScenarioCommands, UnknownKeyInACommand) {
  const std::string e = error_of(doc(R"({"t": 0, "vx": 0.5, "vy": 0, "vz": 0})"));
  EXPECT_EQ(e.rfind("scenarios/x.json:6: commands[0].vz: unknown key in a command; accepted keys: t, vx, vy, wz, "
                    "speed, heading, stop, reset, gait; a command is exactly one of: ",
                    0),
            0u)
      << e;
}

TEST(ScenarioCommands, WaveMotionNeedsAllThreeRates) {
  std::string e = error_of(doc(R"({"t": 0, "vx": 0.5, "vy": 0})"));
  EXPECT_EQ(e,
            "scenarios/x.json:6: commands[0].wz: missing; a wave-gait motion command needs all of vx, vy [m/s] "
            "and wz [rad/s]");
  e = error_of(doc(R"({"t": 0, "wz": 0.1})"));
  EXPECT_HAS(e, "commands[0].vx: missing");
  e = error_of(doc(R"({"t": 0, "vx": 0.5, "vy": "0", "wz": 0})"));
  EXPECT_EQ(e,
            "scenarios/x.json:6: commands[0].vy: expected a number (vy is a body rate [m/s], a finite number), "
            "got a string \"0\"");
}

TEST(ScenarioCommands, FtlMotionNeedsSpeedAndHeading) {
  std::string e = error_of(doc(R"({"t": 0, "speed": 0.5})", "", "\"ftl\""));
  EXPECT_EQ(e,
            "scenarios/x.json:6: commands[0].heading: missing; an FTL motion command needs both speed [m/s] and "
            "heading [rad]");
  e = error_of(doc(R"({"t": 0, "speed": null, "heading": 0})", "", "\"ftl\""));
  EXPECT_HAS(e, "commands[0].speed: expected a number (speed [m/s] is a finite number), got null");
}

TEST(ScenarioCommands, WaveKeyInFtlScenario) {
  const std::string e = error_of(doc(R"({"t": 0, "speed": 0.5, "heading": 0},
    {"t": 0.5, "vx": 0.5, "vy": 0, "wz": 0})",
                                     "", "\"ftl\""));
  EXPECT_EQ(e.rfind("scenarios/x.json:7: commands[1].vx: a wave-gait key, but the gait at this command is ftl (from "
                    "the scenario's \"gait\"); FTL motion takes speed and heading",
                    0),
            0u)
      << e;
}

TEST(ScenarioCommands, FtlKeyInWaveScenario) {
  const std::string e = error_of(doc(R"({"t": 0, "heading": 0, "speed": 0.5})"));
  EXPECT_EQ(e.rfind("scenarios/x.json:6: commands[0].heading: an FTL key, but the gait at this command is wave (from "
                    "the scenario's \"gait\"); wave-gait motion takes vx, vy and wz",
                    0),
            0u)
      << e;
}

TEST(ScenarioCommands, ResetChangesTheGaitForLaterCommands) {
  std::string e = error_of(doc(R"({"t": 0, "vx": 0.5, "vy": 0, "wz": 0},
    {"t": 1, "reset": true, "gait": "ftl"},
    {"t": 2, "vx": 0.5, "vy": 0, "wz": 0})"));
  EXPECT_HAS(e,
             "scenarios/x.json:8: commands[2].vx: a wave-gait key, but the gait at this command is ftl (from the "
             "reset at commands[1])");
  // a reset without gait keeps the current one
  e = error_of(doc(R"({"t": 0, "vx": 0.5, "vy": 0, "wz": 0},
    {"t": 1, "reset": true},
    {"t": 2, "speed": 0.5, "heading": 0})"));
  EXPECT_HAS(e, "commands[2].speed: an FTL key, but the gait at this command is wave (from the scenario's \"gait\")");
  e = error_of(doc(R"({"t": 0, "reset": true, "gait": "trot"})"));
  EXPECT_EQ(e, "scenarios/x.json:6: commands[0].gait: \"trot\" is not a gait; accepted: \"wave\", \"ftl\", \"creep\"");
}

TEST(ScenarioCommands, MixedKindsAreRejected) {
  std::string e = error_of(doc(R"({"t": 0, "vx": 0.5, "vy": 0, "wz": 0, "speed": 0.5})"));
  EXPECT_EQ(
      e.rfind("scenarios/x.json:6: commands[0].speed: \"speed\" belongs to an FTL motion (speed, heading) command, "
              "but this command is a wave-gait motion (vx, vy, wz) (from \"vx\"); a command is exactly one of: ",
              0),
      0u)
      << e;
  e = error_of(doc(R"({"t": 0, "stop": true, "vx": 0})"));
  EXPECT_HAS(e,
             "commands[0].vx: \"vx\" belongs to a wave-gait motion (vx, vy, wz) command, but this command is a stop");
  e = error_of(doc(R"({"t": 0, "reset": true, "stop": true})"));
  EXPECT_HAS(e, "commands[0].stop: \"stop\" belongs to a stop command, but this command is a reset");
  e = error_of(doc(R"({"t": 0, "vx": 0.5, "vy": 0, "wz": 0, "gait": "wave"})"));
  EXPECT_HAS(e, "commands[0].gait: \"gait\" belongs to a reset command, but this command is a wave-gait motion");
}

TEST(ScenarioCommands, StopAndResetMustBeTrue) {
  std::string e = error_of(doc(R"({"t": 0, "stop": false})"));
  EXPECT_EQ(e,
            "scenarios/x.json:6: commands[0].stop: false is not accepted; a stop command is {\"t\": T, \"stop\": "
            "true} (to keep moving, leave the command out)");
  e = error_of(doc(R"({"t": 0, "reset": false})"));
  EXPECT_EQ(e,
            "scenarios/x.json:6: commands[0].reset: false is not accepted; a reset command is {\"t\": T, \"reset\": "
            "true, \"gait\": \"wave\"|\"ftl\"|\"creep\"} (gait optional)");
  e = error_of(doc(R"({"t": 0, "stop": 1})"));
  EXPECT_EQ(e, "scenarios/x.json:6: commands[0].stop: expected true, got a number 1");
  e = error_of(doc(R"({"t": 0, "reset": "yes"})"));
  EXPECT_EQ(e, "scenarios/x.json:6: commands[0].reset: expected true, got a string \"yes\"");
}

TEST(ScenarioCommands, GaitOnlyWithReset) {
  const std::string e = error_of(doc(R"({"t": 0, "gait": "ftl"})"));
  EXPECT_EQ(e,
            "scenarios/x.json:6: commands[0].gait: \"gait\" in a command is accepted only with \"reset\": true (the "
            "gait changes only through a reset)");
}

TEST(ScenarioCommands, ACommandNeedsAnAction) {
  const std::string e = error_of(doc(R"({"t": 0})"));
  EXPECT_EQ(e.rfind("scenarios/x.json:6: commands[0]: the command has no action (only \"t\"); a command is exactly one "
                    "of: ",
                    0),
            0u)
      << e;
}

TEST(ScenarioCommands, LinesOfFieldsOnMultiLineCommands) {
  const std::string text = R"({
  "gait": "wave",
  "dt": 0.01,
  "duration": 2,
  "commands": [
    {
      "t": 0,
      "vx": 0.5,
      "vy": 0,
      "wz": 0
    },
    {
      "t": 1,
      "vx": 0.5,
      "vy": 0,
      "wz": false
    }
  ]
})";
  EXPECT_EQ(error_of(text, "m.json"),
            "m.json:16: commands[1].wz: expected a number (wz is a body rate [rad/s], a finite number), got a boolean "
            "false");
  // a missing key: the line of its object
  std::string missing = text;
  missing.replace(missing.find(",\n      \"wz\": false"), std::string(",\n      \"wz\": false").size(), "");
  EXPECT_EQ(error_of(missing, "m.json").rfind("m.json:12: commands[1].wz: missing", 0), 0u)
      << error_of(missing, "m.json");
}

TEST(ScenarioCommands, OutOfRangeValuesAreLegalAndNotClamped) {
  Scenario s = parse_scenario(doc(R"({"t": 0, "vx": 5, "vy": -3, "wz": 2})"), "a.json");
  EXPECT_EQ(s.commands[0].input.vx, 5.0);
  EXPECT_EQ(s.commands[0].input.vy, -3.0);
  EXPECT_EQ(s.commands[0].input.wz, 2.0);
  s = parse_scenario(doc(R"({"t": 0, "speed": -1, "heading": 3})", "", "\"ftl\""), "a.json");
  EXPECT_EQ(s.commands[0].input.speed, -1.0);
  EXPECT_EQ(s.commands[0].input.heading, 3.0);
}

TEST(ScenarioCommands, CommandsAtOrAfterTheDurationAreAccepted) {
  Scenario s = parse_scenario(doc(R"({"t": 0, "vx": 0.5, "vy": 0, "wz": 0},
    {"t": 1.0, "stop": true},
    {"t": 7, "stop": true})"),
                              "a.json");
  ASSERT_EQ(s.commands.size(), 3u);
  EXPECT_EQ(s.active_command(s.ticks()).index, 0);  // they never become active
}

// ---------- valid scenarios ----------

TEST(ScenarioValid, RoundTripWithOptions) {
  const std::string text = R"({
  "name": "round trip",
  "description": "every kind of command",
  "gait": "wave",
  "dt": 0.005,
  "duration": 12.5,
  "working_volume": "full",
  "min_period": 1.2,
  "decel_factors": "text",
  "period_law": "listing",
  "commands": [
    {"t": 0, "vx": 0.5, "vy": 0.1, "wz": -0.05},
    {"t": 2.5, "stop": true},
    {"t": 4, "reset": true, "gait": "ftl"},
    {"t": 5, "speed": 0.4, "heading": 0.05},
    {"t": 8, "stop": true},
    {"t": 9, "reset": true},
    {"t": 10, "speed": 0.3, "heading": -0.1}
  ]
})";
  Scenario s = parse_scenario(text, "dir/rt.json");
  EXPECT_EQ(s.path, "dir/rt.json");
  EXPECT_EQ(s.name, "round trip");
  EXPECT_EQ(s.description, "every kind of command");
  EXPECT_EQ(s.gait, Gait::Wave);
  EXPECT_EQ(s.dt, 0.005);
  EXPECT_EQ(s.duration, 12.5);
  EXPECT_EQ(s.working_volume, WorkingVolumeMode::Full);
  EXPECT_EQ(s.min_period, 1.2);
  EXPECT_EQ(s.decel_factors, DecelFactors::Text);
  EXPECT_EQ(s.period_law, PeriodLaw::Listing);
  EXPECT_EQ(s.ticks(), 2500);
  EXPECT_EQ(s.sha256, sha256_hex(text));
  ASSERT_EQ(s.commands.size(), 7u);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(s.commands[i].index, i);

  const auto& c = s.commands;
  EXPECT_EQ(c[0].t, 0.0);
  EXPECT_EQ(c[0].input.kind, DriverInput::Kind::Motion);
  EXPECT_EQ(c[0].input.gait, Gait::Wave);
  EXPECT_EQ(c[0].input.vx, 0.5);
  EXPECT_EQ(c[0].input.vy, 0.1);
  EXPECT_EQ(c[0].input.wz, -0.05);
  EXPECT_EQ(c[1].t, 2.5);
  EXPECT_EQ(c[1].input.kind, DriverInput::Kind::Stop);
  EXPECT_EQ(c[1].input.gait, Gait::Wave);
  EXPECT_EQ(c[2].input.kind, DriverInput::Kind::Reset);
  EXPECT_EQ(c[2].input.gait, Gait::Ftl);
  EXPECT_EQ(c[3].input.kind, DriverInput::Kind::Motion);
  EXPECT_EQ(c[3].input.gait, Gait::Ftl);
  EXPECT_EQ(c[3].input.speed, 0.4);
  EXPECT_EQ(c[3].input.heading, 0.05);
  EXPECT_EQ(c[3].input.vx, 0.0);
  EXPECT_EQ(c[4].input.kind, DriverInput::Kind::Stop);
  EXPECT_EQ(c[4].input.gait, Gait::Ftl);
  EXPECT_EQ(c[5].input.kind, DriverInput::Kind::Reset);
  EXPECT_EQ(c[5].input.gait, Gait::Ftl);  // keeps the current gait
  EXPECT_EQ(c[6].input.heading, -0.1);

  const nlohmann::json o = s.options_json();
  EXPECT_EQ(o.at("scenario"), "dir/rt.json");
  EXPECT_EQ(o.at("sha256"), s.sha256);
  EXPECT_EQ(o.at("name"), "round trip");
  EXPECT_EQ(o.at("description"), "every kind of command");
  EXPECT_EQ(o.at("gait"), "wave");
  EXPECT_EQ(o.at("dt"), 0.005);
  EXPECT_EQ(o.at("duration"), 12.5);
  EXPECT_EQ(o.at("ticks"), 2500);
  EXPECT_EQ(o.at("working_volume"), "full");
  EXPECT_EQ(o.at("min_period"), 1.2);
  EXPECT_EQ(o.at("decel_factors"), "text");
  EXPECT_EQ(o.at("period_law"), "listing");
  EXPECT_EQ(o.at("command_count"), 7);
}

TEST(ScenarioValid, DefaultsOfOptionalKeys) {
  Scenario s = parse_scenario(doc(), "some/dir/walk_1.json");
  EXPECT_EQ(s.name, "walk_1");  // the file's stem
  EXPECT_EQ(s.description, "");
  EXPECT_EQ(s.working_volume, WorkingVolumeMode::Constrained);
  EXPECT_EQ(s.min_period, thesis::kDefaultMinPeriod);
  EXPECT_EQ(s.decel_factors, DecelFactors::Listing);
  EXPECT_EQ(s.period_law, PeriodLaw::Listing);
  const nlohmann::json o = s.options_json();
  EXPECT_EQ(o.at("working_volume"), "constrained");
  EXPECT_EQ(o.at("min_period"), 0.8);
  EXPECT_EQ(o.at("decel_factors"), "listing");
  EXPECT_EQ(o.at("name"), "walk_1");
}

TEST(ScenarioValid, KeysInAnyOrder) {
  Scenario s = parse_scenario(
      R"({"commands": [{"wz": 0, "t": 0, "vy": 0, "vx": 1}], "duration": 3, "dt": 0.02, "gait": "wave"})", "a.json");
  EXPECT_EQ(s.commands[0].input.vx, 1.0);
  EXPECT_EQ(s.ticks(), 150);
}

TEST(ScenarioValid, Ticks) {
  Scenario s;
  s.duration = 1.0;
  s.dt = 0.003;
  EXPECT_EQ(s.ticks(), 333);  // round(333.33)
  s.duration = 1.0;
  s.dt = 0.0015;
  EXPECT_EQ(s.ticks(), 667);  // round(666.67)
  s.duration = 20.0;
  s.dt = 0.01;
  EXPECT_EQ(s.ticks(), 2000);
  s.duration = 0.3;
  s.dt = 0.1;
  EXPECT_EQ(s.ticks(), 3);  // 2.9999999999999996 rounds to 3
}

TEST(ScenarioValid, ActiveCommandAtBoundaries) {
  Scenario s = parse_scenario(R"({"gait": "wave", "dt": 0.1, "duration": 2, "commands": [
    {"t": 0, "vx": 0.1, "vy": 0, "wz": 0},
    {"t": 0.5, "vx": 0.2, "vy": 0, "wz": 0},
    {"t": 0.55, "vx": 0.3, "vy": 0, "wz": 0},
    {"t": 1.0, "stop": true}]})",
                              "a.json");
  // tick k uses the command active at (k-1)*dt
  EXPECT_EQ(s.active_command(1).index, 0);   // t = 0
  EXPECT_EQ(s.active_command(5).index, 0);   // t = 0.4
  EXPECT_EQ(s.active_command(6).index, 1);   // t = 0.5: the command at 0.5 is active in its own tick
  EXPECT_EQ(s.active_command(7).index, 2);   // t = 0.6
  EXPECT_EQ(s.active_command(10).index, 2);  // t = 0.9
  EXPECT_EQ(s.active_command(11).index, 3);  // t = 1.0
  EXPECT_EQ(s.active_command(20).index, 3);
  EXPECT_EQ(s.active_command(1000).index, 3);
  EXPECT_EQ(s.active_command(0).index, 0);  // before the first tick: as tick 1
}

TEST(ScenarioValid, ActiveCommandToleratesRounding) {
  // 11 * 0.03 = 0.32999999999999996 < 0.33: the 1e-9 tolerance makes the command active in tick 12
  Scenario s = parse_scenario(R"({"gait": "wave", "dt": 0.03, "duration": 1, "commands": [
    {"t": 0, "vx": 0.1, "vy": 0, "wz": 0},
    {"t": 0.33, "stop": true}]})",
                              "a.json");
  ASSERT_LT(11 * 0.03, 0.33);
  EXPECT_EQ(s.active_command(11).index, 0);
  EXPECT_EQ(s.active_command(12).index, 1);
}

TEST(ScenarioValid, ShippedScenariosParse) {
  const fs::path dir = kRepo / "scenarios";
  ASSERT_TRUE(fs::is_directory(dir)) << dir;
  int n = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".json") continue;
    ++n;
    SCOPED_TRACE(entry.path().string());
    Scenario s;
    ASSERT_NO_THROW(s = load_scenario(entry.path().string()));
    EXPECT_EQ(s.name, entry.path().stem().string());
    EXPECT_FALSE(s.description.empty());
    EXPECT_EQ(s.dt, 0.01);
    EXPECT_GT(s.ticks(), 0);
    EXPECT_EQ(s.sha256.size(), 64u);
    for (const ScenarioCommand& c : s.commands) {
      EXPECT_LT(c.t, s.duration);
      EXPECT_TRUE(is_finite(c.input));
    }
  }
  EXPECT_GE(n, 7);
  for (const char* name : {"wave_straight", "wave_sideways", "wave_turn_in_place", "wave_combined", "ftl_straight",
                           "ftl_gentle_turn", "mission"})
    EXPECT_TRUE(fs::exists(dir / (std::string(name) + ".json"))) << name;
}

TEST(ScenarioValid, MissionChangesGaitThroughAReset) {
  Scenario s = load_scenario((kRepo / "scenarios" / "mission.json").string());
  EXPECT_EQ(s.gait, Gait::Wave);
  bool saw_reset = false;
  for (const ScenarioCommand& c : s.commands) {
    if (c.input.kind == DriverInput::Kind::Reset) {
      EXPECT_EQ(c.input.gait, Gait::Ftl);
      saw_reset = true;
    }
    if (saw_reset && c.input.kind == DriverInput::Kind::Motion) {
      EXPECT_EQ(c.input.gait, Gait::Ftl);
    }
  }
  EXPECT_TRUE(saw_reset);
}

// ---------- files and hashes ----------

TEST(ScenarioFile, Sha256OfKnownStrings) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("The quick brown fox jumps over the lazy dog"),
            "d7a8fbb307d7809469ca9abcb0082e4f8d5651e46d3cdb762d02d0bf37c9e592");
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(ScenarioFile, LoadReadsTheBytesAndHashesThem) {
  const fs::path p = fs::temp_directory_path() / ("asv_scenario_test_" + std::to_string(::getpid()) + ".json");
  const std::string text = doc();
  {
    std::ofstream f(p, std::ios::binary);
    f << text;
  }
  Scenario s = load_scenario(p.string());
  EXPECT_EQ(s.path, p.string());
  EXPECT_EQ(s.sha256, sha256_hex(text));
  EXPECT_EQ(s.name, p.stem().string());
  fs::remove(p);
}

TEST(ScenarioFile, MissingFileNamesTheFile) {
  try {
    load_scenario("/nonexistent/dir/nope.json");
    FAIL() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()),
              "/nonexistent/dir/nope.json: cannot open the scenario file: No such file or directory");
  }
}

TEST(ScenarioFile, DirectoryIsNotAScenario) {
  try {
    load_scenario(fs::temp_directory_path().string());
    FAIL() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_HAS(e.what(), fs::temp_directory_path().string() + ": cannot read the scenario file: Is a directory");
  }
}

}  // namespace
}  // namespace asv
