// The run metadata (asv/run_metadata.hpp): the document asv_sim and asv_recorder --run-metadata write.
#include "asv/run_metadata.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

using asv::RunMetadata;
using nlohmann::json;

RunMetadata sim_like() {
  RunMetadata m;
  m.version = "abc123";
  m.program = "asv_sim";
  m.transport = "memq://";
  m.clock = "lockstep";
  m.scenario = {{"name", "mission"}, {"dt", 0.01}};
  m.options = {{"trace", "out/m.csv"}, {"log", nullptr}};
  m.complete = true;
  m.summary = {{"ticks", 100}, {"distance_m", 1.25}};
  m.extra["vehicle"] = {{"max_slip_m", 0.0}, {"silent_leg_ticks", 0}};
  return m;
}

std::string error_of(const std::string& text) {
  try {
    asv::run_info_from_json(text, "info.json");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error for " << text;
  return "";
}

const std::string kInfo =
    "{\n"
    "  \"program\": \"asv up\",\n"
    "  \"transport\": \"udpm://239.255.76.67:7667?ttl=1\",\n"
    "  \"clock\": \"realtime\",\n"
    "  \"scenario\": null,\n"
    "  \"options\": {\"trace\": \"t.csv\", \"rate\": 100.0, \"log\": null},\n"
    "  \"complete\": false,\n"
    "  \"supervisor_stats\": {\"ticks\": 7},\n"
    "  \"launcher_faults\": [{\"t\": 1.5, \"fault\": \"kill\", \"leg\": 3}]\n"
    "}\n";

TEST(RunMetadata, TheDocumentHasEveryKey) {
  const json j = asv::run_metadata_json(sim_like());
  EXPECT_EQ(j.size(), 9u);
  EXPECT_EQ(j["version"], "abc123");
  EXPECT_EQ(j["program"], "asv_sim");
  EXPECT_EQ(j["transport"], "memq://");
  EXPECT_EQ(j["clock"], "lockstep");
  EXPECT_EQ(j["scenario"]["dt"], 0.01);
  EXPECT_TRUE(j["options"]["log"].is_null());
  EXPECT_EQ(j["complete"], true);
  EXPECT_EQ(j["summary"]["distance_m"], 1.25);
  EXPECT_EQ(j["vehicle"]["silent_leg_ticks"], 0);
  RunMetadata bare;
  const json b = asv::run_metadata_json(bare);  // no scenario, no summary: null, never missing
  EXPECT_TRUE(b.contains("scenario") && b["scenario"].is_null());
  EXPECT_TRUE(b.contains("summary") && b["summary"].is_null());
  EXPECT_TRUE(b["options"].is_object());
}

TEST(RunMetadata, OnlyKnownFurtherKeys) {
  RunMetadata m = sim_like();
  m.extra["summary"] = 3;  // would overwrite a key of its own
  EXPECT_THROW(asv::run_metadata_json(m), std::invalid_argument);
  m.extra = json::object({{"supervisor_stats", {{"ticks", 1}}}, {"launcher_faults", json::array()}});
  EXPECT_NO_THROW(asv::run_metadata_json(m));
}

TEST(RunMetadata, WrittenNextToTheTraceSortedWithTwoSpacesAndANewline) {
  EXPECT_EQ(asv::run_metadata_path("out/mission.csv"), "out/mission.csv.json");
  const std::string path = (std::filesystem::temp_directory_path() / "asv_run_metadata_test.csv.json").string();
  asv::write_run_metadata(path, sim_like());
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  const std::string text = s.str();
  std::remove(path.c_str());
  EXPECT_EQ(text, asv::run_metadata_json(sim_like()).dump(2) + "\n");
  EXPECT_EQ(text.rfind("{\n  \"clock\": \"lockstep\",\n  \"complete\": true,\n", 0), 0u) << text;
  EXPECT_NE(text.find("\n  \"version\": \"abc123\"\n}\n"), std::string::npos) << text;
  EXPECT_THROW(asv::write_run_metadata("/nonexistent-dir/x.csv.json", sim_like()), std::runtime_error);
  try {
    asv::write_run_metadata("/nonexistent-dir/x.csv.json", sim_like());
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "/nonexistent-dir/x.csv.json: cannot write the run metadata");
  }
}

TEST(RunMetadata, TheLaunchersRunInfo) {
  const RunMetadata m = asv::run_info_from_json(kInfo, "info.json");
  EXPECT_EQ(m.program, "asv up");
  EXPECT_EQ(m.transport, "udpm://239.255.76.67:7667?ttl=1");
  EXPECT_EQ(m.clock, "realtime");
  EXPECT_TRUE(m.scenario.is_null());
  EXPECT_EQ(m.options["rate"], 100.0);
  EXPECT_TRUE(m.options["rate"].is_number_float());
  EXPECT_FALSE(m.complete);
  EXPECT_EQ(m.extra["supervisor_stats"]["ticks"], 7);
  EXPECT_EQ(m.extra["launcher_faults"][0]["leg"], 3);
  EXPECT_TRUE(m.version.empty());  // the writer's own
  EXPECT_TRUE(m.summary.is_null());
  // no statistics, no launcher faults: the keys are left out, as the launcher always did
  std::string none = kInfo;
  for (const std::pair<std::string, std::string>& r : {std::pair<std::string, std::string>{"{\"ticks\": 7}", "null"},
                                                       {"[{\"t\": 1.5, \"fault\": \"kill\", \"leg\": 3}]", "[]"}})
    none.replace(none.find(r.first), r.first.size(), r.second);
  const json j = asv::run_metadata_json(asv::run_info_from_json(none, "info.json"));
  EXPECT_FALSE(j.contains("supervisor_stats"));
  EXPECT_FALSE(j.contains("launcher_faults"));
}

TEST(RunMetadata, BadRunInfoNamesFileLineFieldAndWhatIsAccepted) {
  auto with = [](const std::string& from, const std::string& to) {
    std::string t = kInfo;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  EXPECT_EQ(error_of(with("\"realtime\"", "\"fast\"")),
            "info.json:4: clock: expected \"lockstep\" or \"realtime\", got a string \"fast\"");
  EXPECT_EQ(error_of(with("\"complete\": false", "\"complete\": 0")),
            "info.json:7: complete: expected true or false (whether the run ended with status 0), got a number 0");
  EXPECT_EQ(error_of(with("\"program\": \"asv up\"", "\"program\": \"\"")),
            "info.json:2: program: expected a non-empty string naming the program that ran the set, e.g. \"asv "
            "up\", got a string \"\"");
  EXPECT_EQ(error_of(with("\"scenario\": null", "\"scenario\": []")),
            "info.json:5: scenario: expected an object (the scenario's options) or null, got an array");
  EXPECT_EQ(error_of(with("  \"complete\": false,\n", "")),
            "info.json:1: complete: missing required key; accepted: true or false: whether the run ended with "
            "status 0");
  EXPECT_EQ(error_of(with("\"clock\"", "\"summary\": {}, \"clock\"")),
            "info.json:4: summary: written by the metadata writer itself, not taken from the run info");
  EXPECT_EQ(error_of(with("\"clock\"", "\"colour\": 1, \"clock\"")),
            "info.json:4: colour: unknown key; accepted keys: program, transport, clock, scenario, options, complete, "
            "supervisor_stats (optional), launcher_faults (optional)");
  EXPECT_EQ(error_of(with("\"launcher_faults\": [", "\"launcher_faults\": {\"x\": [")),
            "info.json:11:1: syntax error: while parsing object - unexpected end of input; expected '}' (is a ',' "
            "missing before it?)");
  EXPECT_EQ(error_of("[1, 2]"),
            "info.json:1: top level: expected an object with program, transport, clock, scenario, options, "
            "complete, supervisor_stats (optional), launcher_faults (optional), got an array");
}

}  // namespace
