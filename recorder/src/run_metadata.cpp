#include "asv/run_metadata.hpp"

#include <fstream>
#include <stdexcept>

#include "asv/json_position.hpp"

namespace asv {

const char* const kRunMetadataExtraKeys[3] = {"vehicle", "supervisor_stats", "launcher_faults"};

namespace {

bool is_extra_key(const std::string& k) {
  for (const char* e : kRunMetadataExtraKeys)
    if (k == e) return true;
  return false;
}

}  // namespace

std::string run_metadata_path(const std::string& trace_path) { return trace_path + ".json"; }

nlohmann::json run_metadata_json(const RunMetadata& m) {
  nlohmann::json j;
  j["version"] = m.version;
  j["program"] = m.program;
  j["transport"] = m.transport;
  j["clock"] = m.clock;
  j["scenario"] = m.scenario;
  j["options"] = m.options;
  j["complete"] = m.complete;
  j["summary"] = m.summary;
  for (const auto& kv : m.extra.items()) {
    if (!is_extra_key(kv.key()))
      throw std::invalid_argument("run metadata: \"" + kv.key() +
                                  "\" is not a further key (vehicle, supervisor_stats, launcher_faults)");
    j[kv.key()] = kv.value();
  }
  return j;
}

void write_run_metadata(const std::string& path, const RunMetadata& m) {
  const nlohmann::json j = run_metadata_json(m);
  std::ofstream f(path, std::ios::binary);
  f << j.dump(2) << "\n";
  f.close();
  if (!f) throw std::runtime_error(path + ": cannot write the run metadata");
}

RunMetadata run_info_from_json(const std::string& text, const std::string& file) {
  namespace jp = json_position;
  const jp::LocatedJson doc = jp::parse(text, file);
  if (!doc.error.empty()) throw std::runtime_error(doc.error);
  auto fail = [&](const std::string& field, const std::string& msg) {
    const int line = jp::line_for(doc.lines, field);
    throw std::runtime_error(file + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " +
                             (field.empty() ? std::string("top level") : field) + ": " + msg);
  };
  const jp::ojson& o = doc.root;
  const std::string keys =
      "program, transport, clock, scenario, options, complete, supervisor_stats (optional), launcher_faults "
      "(optional)";
  if (!o.is_object()) fail("", "expected an object with " + keys + ", got " + jp::describe(o));
  for (const auto& kv : o.items()) {
    const std::string& k = kv.key();
    if (k == "version" || k == "summary")
      fail(jp::member_path("", k), "written by the metadata writer itself, not taken from the run info");
    if (k != "program" && k != "transport" && k != "clock" && k != "scenario" && k != "options" && k != "complete" &&
        k != "supervisor_stats" && k != "launcher_faults")
      fail(jp::member_path("", k), "unknown key; accepted keys: " + keys);
  }
  auto need = [&](const char* k, const std::string& accepted) -> const jp::ojson& {
    if (!o.contains(k)) fail(k, "missing required key; accepted: " + accepted);
    return o[k];
  };
  auto string = [&](const char* k, const std::string& accepted) {
    const jp::ojson& v = need(k, accepted);
    if (!v.is_string() || v.get<std::string>().empty()) fail(k, "expected " + accepted + ", got " + jp::describe(v));
    return v.get<std::string>();
  };
  RunMetadata m;
  m.program = string("program", "a non-empty string naming the program that ran the set, e.g. \"asv up\"");
  m.transport = string("transport", "a non-empty string, the LCM URL of the run");
  m.clock = string("clock", "\"lockstep\" or \"realtime\"");
  if (m.clock != "lockstep" && m.clock != "realtime")
    fail("clock", "expected \"lockstep\" or \"realtime\", got " + jp::describe(o["clock"]));
  const jp::ojson& sc = need("scenario", "the scenario's options (an object, asv_supervisor --check) or null");
  if (!sc.is_object() && !sc.is_null())
    fail("scenario", "expected an object (the scenario's options) or null, got " + jp::describe(sc));
  const jp::ojson& opts = need("options", "an object of the run's options by name");
  if (!opts.is_object()) fail("options", "expected an object of the run's options by name, got " + jp::describe(opts));
  const jp::ojson& complete = need("complete", "true or false: whether the run ended with status 0");
  if (!complete.is_boolean())
    fail("complete", "expected true or false (whether the run ended with status 0), got " + jp::describe(complete));
  // the writer's documents are unordered JSON objects (keys sorted on output), like asv_sim's
  m.scenario = nlohmann::json::parse(sc.dump());
  m.options = nlohmann::json::parse(opts.dump());
  m.complete = complete.get<bool>();
  if (o.contains("supervisor_stats")) {
    const jp::ojson& v = o["supervisor_stats"];
    if (!v.is_object() && !v.is_null())
      fail("supervisor_stats", "expected an object (asv_supervisor --stats-json) or null, got " + jp::describe(v));
    if (!v.is_null()) m.extra["supervisor_stats"] = nlohmann::json::parse(v.dump());
  }
  if (o.contains("launcher_faults")) {
    const jp::ojson& v = o["launcher_faults"];
    if (!v.is_array())
      fail("launcher_faults", "expected an array of the faults the launcher injected, got " + jp::describe(v));
    if (!v.empty()) m.extra["launcher_faults"] = nlohmann::json::parse(v.dump());  // none: no key
  }
  return m;
}

}  // namespace asv
