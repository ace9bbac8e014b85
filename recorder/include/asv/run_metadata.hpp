// The run's metadata, written next to a trace as TRACE.json (TRACE being the trace's path, e.g.
// out/mission.csv.json): which program ran what, how, with which options, whether the run completed,
// and the run summary. One writer for both ways to run: asv_sim calls write_run_metadata itself;
// for ./asv up the launcher puts what only it knows into a JSON file and runs
// `asv_recorder --run-metadata TRACE --run-info INFO.json [--summary-from SUMMARY.json]` (see
// recorder/main.cpp and docs/processes.md).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace asv {

struct RunMetadata {
  std::string version;                                // the build's git version
  std::string program;                                // "asv_sim", "asv up"
  std::string transport;                              // "memq://", the set's LCM URL
  std::string clock;                                  // "lockstep" or "realtime"
  nlohmann::json scenario;                            // Scenario::options_json(); null: none
  nlohmann::json options = nlohmann::json::object();  // the run's options, by name
  bool complete = false;                              // the run ended with status 0
  nlohmann::json summary;                             // RunSummary::json() as an object; null: none
  // Further keys, each written only by who has it: "vehicle" (asv_sim), "supervisor_stats" and
  // "launcher_faults" (./asv up).
  nlohmann::json extra = nlohmann::json::object();
};

// The keys RunMetadata::extra may hold.
extern const char* const kRunMetadataExtraKeys[3];

// TRACE.json for the trace TRACE.
std::string run_metadata_path(const std::string& trace_path);

// The document: version, program, transport, clock, scenario, options, complete, summary and the
// extra keys. Throws std::invalid_argument for an extra key that is not in kRunMetadataExtraKeys.
nlohmann::json run_metadata_json(const RunMetadata& m);

// Writes the document to `path` (two-space indent, keys sorted, a final newline); throws
// std::runtime_error "PATH: cannot write the run metadata" when it cannot.
void write_run_metadata(const std::string& path, const RunMetadata& m);

// The launcher's part, read from the JSON text `text` of the file `file`: an object with "program",
// "transport", "clock" (strings), "scenario" (an object or null), "options" (an object), "complete"
// (a boolean) and optionally "supervisor_stats" (an object; null: left out) and "launcher_faults"
// (an array; empty: left out). Version and summary are not taken from it (the writer adds its own).
// Throws
// std::runtime_error "FILE[:LINE]: FIELD: what is wrong; what is accepted".
RunMetadata run_info_from_json(const std::string& text, const std::string& file);

}  // namespace asv
