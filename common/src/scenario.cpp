// Scenario files (docs/scenarios.md). The document is parsed with the line of every key and array
// element (asv/json_position.hpp), so that field errors can name the line as well as the field.
#include "asv/scenario.hpp"

#include <openssl/evp.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <limits>
#include <map>
#include <memory>

#include "asv/json_position.hpp"
#include "asv/number_text.hpp"
#include "asv/terrain_file.hpp"

namespace asv {

namespace {

// The line of every field, for errors that name it (asv/json_position.hpp).
using json_position::describe;
using json_position::element_path;
using json_position::member_path;
using json_position::ojson;

constexpr double kMaxDt = 0.1;           // [s]: coarser ticks break the rate filters (tau >= 0.1 s)
constexpr double kMaxTicks = 1e9;        // duration / dt beyond this is a typo, not a run
constexpr double kTimeTolerance = 1e-9;  // [s]: command t vs. tick start

const char* to_string_decel(DecelFactors d) { return d == DecelFactors::Text ? "text" : "listing"; }

// Numbers in messages: "0.5", "1", "100", "1e+300" (asv/number_text.hpp).
std::string num(double v) { return number_text(v); }

// Validation of the parsed document. Every error names the file, the line of the field (when the file
// has one) and the field.
class Checker {
 public:
  Checker(const std::string& file, const std::map<std::string, int>& lines) : file_(file), lines_(lines) {}

  [[noreturn]] void fail(const std::string& field, const std::string& msg) const {
    int line = line_for(field);
    std::string where = file_ + (line > 0 ? ":" + std::to_string(line) : std::string());
    throw ScenarioError(where + ": " + (field.empty() ? std::string("top level") : field) + ": " + msg);
  }

  double number(const std::string& field, const ojson& v, const std::string& accepted) const {
    if (!v.is_number()) fail(field, "expected a number (" + accepted + "), got " + describe(v));
    double d = v.get<double>();
    if (!std::isfinite(d)) fail(field, "the number is not finite; " + accepted);
    return d;
  }
  std::string string(const std::string& field, const ojson& v) const {
    if (!v.is_string()) fail(field, "expected a string, got " + describe(v));
    return v.get<std::string>();
  }
  bool boolean(const std::string& field, const ojson& v, const std::string& accepted) const {
    if (!v.is_boolean()) fail(field, "expected " + accepted + ", got " + describe(v));
    return v.get<bool>();
  }
  template <typename E>
  E choice(const std::string& field, const ojson& v, const std::vector<std::pair<const char*, E>>& options,
           const char* what) const {
    std::string accepted;
    for (const auto& o : options) accepted += std::string(accepted.empty() ? "" : ", ") + "\"" + o.first + "\"";
    if (!v.is_string())
      fail(field, "expected a string naming " + std::string(what) + " (" + accepted + "), got " + describe(v));
    const std::string s = v.get<std::string>();
    for (const auto& o : options)
      if (s == o.first) return o.second;
    fail(field, v.dump(-1, ' ', true) + " is not " + what + "; accepted: " + accepted);
  }

 private:
  // Line of the field, else of the nearest enclosing field that has one (a missing key: its object).
  int line_for(const std::string& field) const { return json_position::line_for(lines_, field); }

  const std::string& file_;
  const std::map<std::string, int>& lines_;
};

using Applier = void (*)(const Checker&, const ojson& value, const std::string& field, Scenario& s);

void apply_commands(const Checker& c, const ojson& v, const std::string& field, Scenario& s);
void apply_faults(const Checker& c, const ojson& v, const std::string& field, Scenario& s);

// --- The creep gait (docs/creep.md): "gait": "creep" with "sequence" and "placing_offset" -------------------
const std::vector<std::pair<const char*, Gait>> kGaitChoices{
    {"wave", Gait::Wave}, {"ftl", Gait::Ftl}, {"creep", Gait::Creep}};
constexpr const char* kSequenceAccepted =
    "sequence is the creep gait's placing sequence, an integer 1..36 (the gait number of Table 2.1, docs/creep.md)";
constexpr const char* kPlacingOffsetAccepted =
    "placing_offset is the creep gait's phase offset between successive placements within a tripod group, a "
    "fraction of the cycle, a number >= 0 and < 0.1 (0: the tripod gait; docs/creep.md)";

void apply_creep_sequence(const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
  const double d = c.number(f, v, kSequenceAccepted);
  if (d != std::floor(d) || d < 1 || d > kPlacingSequenceCount)
    c.fail(f, num(d) + " is not a placing sequence; " + kSequenceAccepted);
  s.creep.sequence = static_cast<int>(d);
}

void apply_placing_offset(const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
  const double d = c.number(f, v, kPlacingOffsetAccepted);
  if (d < 0.0) c.fail(f, num(d) + " is negative; " + kPlacingOffsetAccepted);
  if (!(d < kMaxPlacingOffset))
    c.fail(f, num(d) +
                  " is not less than 0.1: the start from init.c (six feet down at the tripod swap) needs every "
                  "leg in support, lift-off or placement; " +
                  kPlacingOffsetAccepted);
  s.creep.placing_offset = d;
}

bool uses_creep(const Scenario& s) {
  if (s.gait == Gait::Creep) return true;
  for (const ScenarioCommand& cmd : s.commands)
    if (cmd.input.kind == DriverInput::Kind::Reset && cmd.input.gait == Gait::Creep) return true;
  return false;
}

// After every key: "sequence" is required by a scenario that walks in creep (at t = 0 or after a reset), and the
// two keys are refused by one that does not.
void check_creep_keys(const Checker& c, const ojson& doc, const Scenario& s) {
  if (uses_creep(s)) {
    if (!doc.contains("sequence"))
      c.fail(member_path("", "sequence"),
             std::string("missing; the creep gait needs it (placing_offset defaults to 0): ") + kSequenceAccepted);
    return;
  }
  for (const char* k : {"sequence", "placing_offset"})
    if (doc.contains(k))
      c.fail(
          member_path("", k),
          std::string("accepted only with \"gait\": \"creep\" (or a reset to it); the gait is ") + to_string(s.gait));
}
// ------------------------------------------------------------------------------------------------------------

// --- The terrain (docs/terrain.md): "terrain": {"kind": ..., the kind's keys, "rangefinder": {...}} --------------
constexpr double kMaxSlope = 0.2617993877991494;  // 15 deg [rad]
constexpr const char* kTerrainKinds = "\"level\", \"slope\", \"steps\", \"ditches\", \"rough\" or \"heightfield\"";

// The keys of each kind, with what is accepted (the messages name them).
struct TerrainKey {
  const char* name;
  const char* kinds;  // the kinds that take it, space-separated
  const char* accepted;
};
const TerrainKey kTerrainKeys[] = {
    {"pitch", "slope", "pitch is the rise along earth +x, an angle [rad] of at most 15 deg (0.2618) either way"},
    {"roll", "slope", "roll is the rise along earth +y, an angle [rad] of at most 15 deg (0.2618) either way"},
    {"height", "steps", "height is each riser [m], a number != 0 and at most 1 either way (< 0: steps down)"},
    {"spacing", "steps ditches",
     "spacing is the tread of a step, or the distance from one ditch to the next [m], a number >= 0.2 and <= 100 "
     "(ditches: > width)"},
    {"start", "steps ditches",
     "start is the earth x of the first riser or of the first ditch's near wall [m], a finite number (default 3)"},
    {"count", "steps ditches", "count is how many risers or ditches, an integer >= 0 (default 0: without end)"},
    {"width", "ditches", "width is a ditch's width along x [m], a number >= 0.1 and < spacing"},
    {"depth", "ditches", "depth is a ditch's depth [m], a number > 0 and <= 2"},
    {"amplitude", "rough", "amplitude bounds the heights [m]: a number >= 0 and <= 1"},
    {"correlation_length", "rough", "correlation_length is the lattice of the noise [m], a number >= 0.1 and <= 100"},
    {"seed", "rough", "seed is an integer 0..2^53"},
    {"file", "heightfield",
     "file is a .png (greyscale, 8 or 16 bit) or .csv heightfield, a path relative to the scenario file"},
    {"resolution", "heightfield", "resolution is the sample spacing [m], a number > 0 and <= 0.1"},
    {"scale", "heightfield",
     "scale multiplies each value (PNG: 0..1, CSV: the number) into metres, a finite number (default 1)"},
    {"offset", "heightfield", "offset is added to every height [m], a finite number (default 0)"},
    {"origin", "heightfield",
     "origin is [x, y], the earth position of the grid's corner with the smallest x and y [m] (default: the grid "
     "centred on the earth origin)"},
    {"rangefinder", "level slope steps ditches rough heightfield",
     "rangefinder is an object with the optional keys \"seed\" (an integer 0..2^53), \"range_sigma\" (the range "
     "noise [m], 0..0.5) and \"period\" (the time between scans [s], > 0 and <= 10)"},
};

bool kind_takes(const TerrainKey& k, const std::string& kind) {
  const std::string list = std::string(" ") + k.kinds + " ";
  return list.find(" " + kind + " ") != std::string::npos;
}

std::string terrain_keys_of(const std::string& kind) {
  std::string out;
  for (const TerrainKey& k : kTerrainKeys)
    if (kind_takes(k, kind) && std::string(k.name) != "rangefinder")
      out += (out.empty() ? "" : ", ") + std::string("\"") + k.name + "\"";
  return out.empty() ? "none" : out;
}

std::string scenario_dir(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

void apply_terrain(const Checker& c, const ojson& v, const std::string& field, Scenario& s) {
  using K = TerrainSpec::Kind;
  const std::string acc = std::string("an object {\"kind\": ") + kTerrainKinds + ", and the kind's keys}";
  if (!v.is_object()) c.fail(field, "expected " + acc + ", got " + describe(v));
  const std::string kf = member_path(field, "kind");
  if (!v.contains("kind")) c.fail(field, std::string("missing \"kind\"; accepted: ") + kTerrainKinds);
  ScenarioTerrain t;
  t.spec.kind = c.choice<K>(kf, v["kind"],
                            {{"level", K::Level},
                             {"slope", K::Slope},
                             {"steps", K::Steps},
                             {"ditches", K::Ditches},
                             {"rough", K::Rough},
                             {"heightfield", K::Heightfield}},
                            "a terrain kind");
  const std::string kind = to_string(t.spec.kind);
  for (auto kv = v.begin(); kv != v.end(); ++kv) {
    if (kv.key() == "kind") continue;
    const TerrainKey* key = nullptr;
    for (const TerrainKey& k : kTerrainKeys)
      if (kv.key() == k.name) key = &k;
    if (!key)
      c.fail(member_path(field, kv.key()), "unknown key in terrain; the keys of \"" + kind +
                                               "\": " + terrain_keys_of(kind) + " (and \"rangefinder\")");
    if (!kind_takes(*key, kind))
      c.fail(
          member_path(field, kv.key()), "accepted only with \"kind\": " +
                                            [&] {
                                              std::string ks;
                                              for (std::size_t i = 0, j; i < std::strlen(key->kinds); i = j + 1) {
                                                j = std::string(key->kinds).find(' ', i);
                                                if (j == std::string::npos) j = std::strlen(key->kinds);
                                                ks += (ks.empty() ? "\"" : " or \"") +
                                                      std::string(key->kinds).substr(i, j - i) + "\"";
                                              }
                                              return ks;
                                            }() +
                                            "; the keys of \"" + kind + "\": " + terrain_keys_of(kind));
  }
  auto accepted = [](const char* name) {
    for (const TerrainKey& k : kTerrainKeys)
      if (std::string(name) == k.name) return std::string(k.accepted);
    return std::string();
  };
  // a number key: required or with its default; lo/hi bounds (inclusive unless the flags say otherwise)
  auto number = [&](const char* name, bool required, double fallback, double lo, double hi, bool lo_open = false) {
    const std::string f = member_path(field, name);
    if (!v.contains(name)) {
      if (required)
        c.fail(field, std::string("missing \"") + name + "\" (terrain \"" + kind + "\"); " + accepted(name));
      return fallback;
    }
    const double d = c.number(f, v[name], accepted(name));
    if ((lo_open ? !(d > lo) : !(d >= lo)) || !(d <= hi)) c.fail(f, num(d) + " is out of range; " + accepted(name));
    return d;
  };
  auto integer = [&](const ojson& o, const std::string& f, const std::string& what, double hi) {
    const double d = c.number(f, o, what);
    if (d != std::floor(d) || d < 0 || d > hi) c.fail(f, num(d) + " is not accepted; " + what);
    return d;
  };
  constexpr double kInfNum = std::numeric_limits<double>::infinity();
  constexpr double k2p53 = 9007199254740992.0;
  TerrainSpec& sp = t.spec;
  switch (sp.kind) {
    case K::Level:
      break;
    case K::Slope:
      sp.pitch = number("pitch", false, 0.0, -kMaxSlope, kMaxSlope);
      sp.roll = number("roll", false, 0.0, -kMaxSlope, kMaxSlope);
      break;
    case K::Steps:
      sp.height = number("height", true, 0.0, -1.0, 1.0);
      if (sp.height == 0.0) c.fail(member_path(field, "height"), "0 is not accepted; " + accepted("height"));
      sp.spacing = number("spacing", true, 0.0, 0.2, 100.0);
      break;
    case K::Ditches:
      sp.width = number("width", true, 0.0, 0.1, 100.0);
      sp.depth = number("depth", true, 0.0, 0.0, 2.0, true);
      sp.spacing = number("spacing", true, 0.0, 0.2, 100.0);
      if (!(sp.spacing > sp.width))
        c.fail(member_path(field, "spacing"),
               num(sp.spacing) + " is not greater than the width " + num(sp.width) + "; " + accepted("spacing"));
      break;
    case K::Rough:
      sp.amplitude = number("amplitude", true, 0.0, 0.0, 1.0);
      sp.correlation_length = number("correlation_length", true, 0.0, 0.1, 100.0);
      if (v.contains("seed"))
        sp.seed = static_cast<uint64_t>(integer(v["seed"], member_path(field, "seed"), accepted("seed"), k2p53));
      break;
    case K::Heightfield: {
      const std::string ff = member_path(field, "file");
      if (!v.contains("file")) c.fail(field, "missing \"file\" (terrain \"heightfield\"); " + accepted("file"));
      const std::string rel = c.string(ff, v["file"]);
      if (rel.empty()) c.fail(ff, "empty; " + accepted("file"));
      const double res = number("resolution", true, 0.0, 0.0, 0.1, true);
      const double scale = number("scale", false, 1.0, -kInfNum, kInfNum);
      const double offset = number("offset", false, 0.0, -kInfNum, kInfNum);
      const std::string path = rel[0] == '/' ? rel : scenario_dir(s.path) + rel;
      HeightGrid g;
      try {
        g = load_height_grid(path, res, scale, offset);
      } catch (const TerrainFileError& e) {
        c.fail(ff, e.what());
      }
      if (g.nx < 2 || g.ny < 2 || g.extent_x() < 100.0 - 1e-9 || g.extent_y() < 100.0 - 1e-9)
        c.fail(ff, path + ": " + std::to_string(g.nx) + " x " + std::to_string(g.ny) + " samples at " + num(res) +
                       " m cover " + num(g.extent_x()) + " m x " + num(g.extent_y()) +
                       " m; a heightfield course is at least 100 m x 100 m (" +
                       std::to_string(static_cast<long long>(std::ceil(100.0 / res - 1e-9)) + 1) +
                       " samples a side at this resolution)");
      g.origin_x = -0.5 * g.extent_x(), g.origin_y = -0.5 * g.extent_y();
      if (v.contains("origin")) {
        const std::string of = member_path(field, "origin");
        const ojson& o = v["origin"];
        if (!o.is_array() || o.size() != 2)
          c.fail(of, "expected [x, y], got " + describe(o) + "; " + accepted("origin"));
        g.origin_x = c.number(element_path(of, 0), o[0], accepted("origin"));
        g.origin_y = c.number(element_path(of, 1), o[1], accepted("origin"));
      }
      sp.file = path;
      t.file_sha256 = file_sha256(path);
      sp.grid = std::make_shared<const HeightGrid>(std::move(g));
      break;
    }
  }
  if (sp.kind == K::Steps || sp.kind == K::Ditches) {
    sp.start = number("start", false, 3.0, -1e6, 1e6);
    if (v.contains("count"))
      sp.count = static_cast<int>(integer(v["count"], member_path(field, "count"), accepted("count"), 1e6));
  }
  if (v.contains("rangefinder")) {
    const std::string rf = member_path(field, "rangefinder");
    const ojson& r = v["rangefinder"];
    if (!r.is_object()) c.fail(rf, "expected an object, got " + describe(r) + "; " + accepted("rangefinder"));
    for (auto kv = r.begin(); kv != r.end(); ++kv) {
      const std::string f = member_path(rf, kv.key());
      if (kv.key() == "seed") {
        t.rangefinder.seed = static_cast<uint64_t>(integer(*kv, f, accepted("rangefinder"), k2p53));
      } else if (kv.key() == "range_sigma") {
        const double d = c.number(f, *kv, accepted("rangefinder"));
        if (!(d >= 0.0 && d <= 0.5)) c.fail(f, num(d) + " is out of range; " + accepted("rangefinder"));
        t.rangefinder.range_sigma = d;
      } else if (kv.key() == "period") {
        const double d = c.number(f, *kv, accepted("rangefinder"));
        if (!(d > 0.0 && d <= 10.0)) c.fail(f, num(d) + " is out of range; " + accepted("rangefinder"));
        t.rangefinder.period = d;
      } else {
        c.fail(f, "unknown key in rangefinder; " + accepted("rangefinder"));
      }
    }
  }
  s.terrain = std::move(t);
}

nlohmann::json terrain_json(const ScenarioTerrain& t) {
  const TerrainSpec& sp = t.spec;
  nlohmann::json j{{"kind", to_string(sp.kind)}};
  switch (sp.kind) {
    case TerrainSpec::Kind::Level:
      break;
    case TerrainSpec::Kind::Slope:
      j["pitch"] = sp.pitch, j["roll"] = sp.roll;
      break;
    case TerrainSpec::Kind::Steps:
      j["height"] = sp.height, j["spacing"] = sp.spacing, j["start"] = sp.start, j["count"] = sp.count;
      break;
    case TerrainSpec::Kind::Ditches:
      j["width"] = sp.width, j["depth"] = sp.depth, j["spacing"] = sp.spacing, j["start"] = sp.start,
      j["count"] = sp.count;
      break;
    case TerrainSpec::Kind::Rough:
      j["amplitude"] = sp.amplitude, j["correlation_length"] = sp.correlation_length, j["seed"] = sp.seed;
      break;
    case TerrainSpec::Kind::Heightfield:
      j["file"] = sp.file, j["file_sha256"] = t.file_sha256, j["resolution"] = sp.grid->resolution,
      j["samples"] = {sp.grid->nx, sp.grid->ny}, j["origin"] = {sp.grid->origin_x, sp.grid->origin_y};
      break;
  }
  j["rangefinder"] = {
      {"seed", t.rangefinder.seed}, {"range_sigma", t.rangefinder.range_sigma}, {"period", t.rangefinder.period}};
  return j;
}
// ------------------------------------------------------------------------------------------------------------

// "leg_bus": {"topology": ..., "bitrate": ...}, both optional (docs/legbus.md "The scenario key").
void apply_leg_bus(const Checker& c, const ojson& v, const std::string& field, Scenario& s) {
  const std::string acc =
      "an object with the optional keys \"topology\" (\"shared\" or \"per-leg\") and \"bitrate\" "
      "(\"1M\" or \"500k\")";
  if (!v.is_object()) c.fail(field, "expected " + acc + ", got " + describe(v));
  s.leg_bus.on = true;
  for (auto kv = v.begin(); kv != v.end(); ++kv) {
    const std::string f = member_path(field, kv.key());
    if (kv.key() == "topology")
      s.leg_bus.topology =
          c.choice<std::string>(f, *kv, {{"shared", "shared"}, {"per-leg", "per-leg"}}, "a bus topology");
    else if (kv.key() == "bitrate")
      s.leg_bus.bitrate = c.choice<std::string>(f, *kv, {{"1M", "1M"}, {"500k", "500k"}}, "a bitrate");
    else
      c.fail(f, "unknown key in leg_bus; accepted: " + acc);
  }
}

// The top-level keys, in the order they are checked ("commands" last: it needs the gait).
// Adding a key is one line here (plus its applier).
struct TopKey {
  const char* name;
  bool required;
  const char* accepted;  // shown with a missing required key
  Applier apply;
};
const TopKey kTopKeys[] = {
    {"name", false, "a string",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) { s.name = c.string(f, v); }},
    {"description", false, "a string",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) { s.description = c.string(f, v); }},
    {"gait", true, "\"wave\", \"ftl\" or \"creep\"",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
       s.gait = c.choice<Gait>(f, v, kGaitChoices, "a gait");
     }},
    {"sequence", false, kSequenceAccepted, apply_creep_sequence},
    {"placing_offset", false, kPlacingOffsetAccepted, apply_placing_offset},
    {"dt", true, "the tick [s], a number > 0 and <= 0.1",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
       const std::string acc = "dt is the tick [s], a number > 0 and <= 0.1";
       double d = c.number(f, v, acc);
       if (!(d > 0.0)) c.fail(f, num(d) + " is not > 0; " + acc);
       if (d > kMaxDt) c.fail(f, num(d) + " is greater than 0.1; " + acc);
       s.dt = d;
     }},
    {"duration", true, "the length of the run [s], a number > 0",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
       const std::string acc = "duration is the length of the run [s], a number > 0";
       double d = c.number(f, v, acc);
       if (!(d > 0.0)) c.fail(f, num(d) + " is not > 0; " + acc);
       const double n = d / s.dt;  // "dt" is checked before "duration"
       if (!(n <= kMaxTicks))
         c.fail(f, num(d) + " s is " + num(n) + " ticks of dt " + num(s.dt) + "; at most 1e9 ticks are accepted");
       if (std::llround(n) < 1)
         c.fail(f, num(d) + " s is less than half a tick (dt " + num(s.dt) +
                       "); the run needs at least one tick: duration >= dt / 2");
       s.duration = d;
     }},
    {"working_volume", false, "\"constrained\" or \"full\"",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
       s.working_volume = c.choice<WorkingVolumeMode>(
           f, v, {{"constrained", WorkingVolumeMode::Constrained}, {"full", WorkingVolumeMode::Full}},
           "a working-volume mode");
     }},
    {"min_period", false, "a number > 0 [s]",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
       const std::string acc = "min_period is the deceleration threshold [s], a number > 0";
       double d = c.number(f, v, acc);
       if (!(d > 0.0)) c.fail(f, num(d) + " is not > 0; " + acc);
       s.min_period = d;
     }},
    {"decel_factors", false, "\"listing\" or \"text\"",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
       s.decel_factors = c.choice<DecelFactors>(
           f, v, {{"listing", DecelFactors::Listing}, {"text", DecelFactors::Text}}, "a set of deceleration factors");
     }},
    {"period_law", false, "\"listing\" or \"stability\"",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
       s.period_law = c.choice<PeriodLaw>(f, v, {{"listing", PeriodLaw::Listing}, {"stability", PeriodLaw::Stability}},
                                          "a period law");
     }},
    {"steering_law", false, "\"centroid\" or \"minmax\"",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
       s.steering_law = c.choice<SteeringLaw>(
           f, v, {{"centroid", SteeringLaw::Centroid}, {"minmax", SteeringLaw::Minmax}}, "a steering law (FTL)");
     }},
    {"steering_centroid", false, "\"footholds\" or \"feet\"",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
       s.steering_centroid = c.choice<SteeringCentroid>(
           f, v, {{"footholds", SteeringCentroid::Footholds}, {"feet", SteeringCentroid::Feet}},
           "the centroid of eq. 3.4 (FTL: of the middle and rear footholds, or of those feet)");
     }},
    {"commands", true, "a non-empty array of command objects", apply_commands},
    {"faults", false, "an array of fault objects (docs/fault_tolerance.md)", apply_faults},
    {"auto_restart", false, "true or false",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
       s.auto_restart = c.boolean(f, v, "true or false (restart a killed leg automatically)");
     }},
    {"restart_backoff", false, "a number >= 0 [s]",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
       const std::string acc = "restart_backoff is the time from a kill to the restart in ./asv sim [s], a number >= 0";
       const double d = c.number(f, v, acc);
       if (d < 0.0) c.fail(f, num(d) + " is negative; " + acc);
       s.restart_backoff = d;
     }},
    {"auto_resume", false, "true or false",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
       s.auto_resume = c.boolean(f, v, "true or false (resume walking at once after a recovery)");
     }},
    {"leg_bus", false, "an object {\"topology\": \"shared\"|\"per-leg\", \"bitrate\": \"1M\"|\"500k\"}", apply_leg_bus},
    // the controller's dynamics estimate (docs/dynamics.md "Forces and the ZMP in the controller")
    {"dynamics", false, "true or false",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
       s.dynamics = c.boolean(f, v, "true or false (the supervisor publishes DYNAMICS: forces, ZMP, actuator loads)");
     }},
    {"terrain", false, "an object {\"kind\": ..., the kind's keys} (docs/terrain.md)", apply_terrain},
    // the path of a foot in the air (asv/foot_trajectory.hpp; docs/dynamics.md "A smooth swing")
    {"swing_profile", false, "\"listing\" or \"smooth\"",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
       s.swing = c.choice<SwingProfile>(f, v, {{"listing", SwingProfile::Listing}, {"smooth", SwingProfile::Smooth}},
                                        "a swing profile (listing: ft_traj.c; smooth: leaves and meets the ground at "
                                        "rest)");
     }},
    // the ZMP-aware deceleration and stability check (asv/zmp_limit.hpp; docs/dynamics.md)
    {"decel_law", false, "\"factors\" or \"zmp\"",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
       s.zmp.decel_law = c.choice<DecelLaw>(f, v, {{"factors", DecelLaw::Factors}, {"zmp", DecelLaw::Zmp}},
                                            "a deceleration law (factors: decelerate.c; zmp: limited by the ZMP)");
     }},
    {"stability", false, "\"static\" or \"zmp\"",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
       s.zmp.stability =
           c.choice<StabilityCheck>(f, v, {{"static", StabilityCheck::Static}, {"zmp", StabilityCheck::Zmp}},
                                    "a stability check (static margin, or the ZMP's margin)");
     }},
    {"zmp_margin_min", false, "a number >= 0 and < 1 [m]",
     [](const Checker& c, const ojson& v, const std::string& f, Scenario& s) {
       const std::string acc = "zmp_margin_min is the least ZMP margin [m], a number >= 0 and < 1";
       const double d = c.number(f, v, acc);
       if (!(d >= 0.0 && d < 1.0)) c.fail(f, num(d) + " is not >= 0 and < 1; " + acc);
       s.zmp.margin_min = d;
     }},
};

std::string accepted_top_keys() {
  std::string s;
  for (const TopKey& k : kTopKeys) s += std::string(s.empty() ? "" : ", ") + k.name;
  return s;
}

// Command keys, by the kind of command they belong to.
const char* const kWaveKeys[] = {"vx", "vy", "wz"};
const char* const kFtlKeys[] = {"speed", "heading"};
const char* const kCommandKeys[] = {"t", "vx", "vy", "wz", "speed", "heading", "stop", "reset", "gait"};
const std::string kCommandForms =
    "a command is exactly one of: wave motion {\"t\", \"vx\", \"vy\", \"wz\"}, FTL motion {\"t\", \"speed\", "
    "\"heading\"}, {\"t\", \"stop\": true}, {\"t\", \"reset\": true, \"gait\": \"wave\"|\"ftl\"|\"creep\" (optional)}";

enum class CmdKind { Wave, Ftl, Stop, Reset };
const char* kind_text(CmdKind k) {
  switch (k) {
    case CmdKind::Wave:
      return "a wave-gait motion (vx, vy, wz)";
    case CmdKind::Ftl:
      return "an FTL motion (speed, heading)";
    case CmdKind::Stop:
      return "a stop";
    case CmdKind::Reset:
      return "a reset";
  }
  return "?";
}
bool kind_of_key(const std::string& k, CmdKind& out) {
  for (const char* w : kWaveKeys)
    if (k == w) return out = CmdKind::Wave, true;
  for (const char* w : kFtlKeys)
    if (k == w) return out = CmdKind::Ftl, true;
  if (k == "stop") return out = CmdKind::Stop, true;
  if (k == "reset" || k == "gait") return out = CmdKind::Reset, true;
  return false;
}

void apply_commands(const Checker& c, const ojson& v, const std::string& field, Scenario& s) {
  if (!v.is_array()) c.fail(field, "expected a non-empty array of command objects, got " + describe(v));
  if (v.empty()) c.fail(field, "the array is empty; a scenario needs at least one command, the first at t = 0");

  std::string accepted_keys;
  for (const char* k : kCommandKeys) accepted_keys += std::string(accepted_keys.empty() ? "" : ", ") + k;

  Gait gait = s.gait;
  std::string gait_origin = "the scenario's \"gait\"";
  double prev_t = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const ojson& cmd = v[i];
    const std::string base = element_path(field, i);
    auto at = [&](const char* k) { return member_path(base, k); };
    if (!cmd.is_object()) c.fail(base, "expected a command object, got " + describe(cmd) + "; " + kCommandForms);

    // Unknown keys, then which kind of command this is (the first key of a second kind is the error).
    bool has_kind = false;
    CmdKind kind = CmdKind::Wave;
    std::string first_kind_key;
    for (const auto& kv : cmd.items()) {
      const std::string& k = kv.key();
      if (k == "t") continue;
      CmdKind kk;
      if (!kind_of_key(k, kk))
        c.fail(member_path(base, k),
               "unknown key in a command; accepted keys: " + accepted_keys + "; " + kCommandForms);
      if (!has_kind) {
        has_kind = true;
        kind = kk;
        first_kind_key = k;
      } else if (kk != kind) {
        c.fail(member_path(base, k), "\"" + k + "\" belongs to " + kind_text(kk) + " command, but this command is " +
                                         kind_text(kind) + " (from \"" + first_kind_key + "\"); " + kCommandForms);
      }
    }

    // t
    if (!cmd.contains("t")) c.fail(base, "missing \"t\"; every command needs t [s], a number >= 0");
    const std::string t_acc = "t is the time the command starts [s], a number >= 0";
    double t = c.number(at("t"), cmd["t"], t_acc);
    if (t < 0.0) c.fail(at("t"), num(t) + " is negative; " + t_acc);
    if (i == 0 && t != 0.0)
      c.fail(at("t"), num(t) + " is not 0; the first command's t must be 0 (the run starts with it)");
    if (i > 0 && !(t > prev_t))
      c.fail(at("t"),
             num(t) + " is not greater than the previous command's t (" + num(prev_t) + "); t must rise strictly");
    prev_t = t;

    if (!has_kind) c.fail(base, "the command has no action (only \"t\"); " + kCommandForms);

    ScenarioCommand sc{t, DriverInput{}, static_cast<int>(i)};
    DriverInput& in = sc.input;
    switch (kind) {
      case CmdKind::Wave:
      case CmdKind::Ftl: {
        const bool wave = kind == CmdKind::Wave;
        if ((gait == Gait::Wave) != wave)
          c.fail(
              at(first_kind_key.c_str()),
              std::string(wave ? "a wave-gait" : "an FTL") + " key, but the gait at this command is " +
                  to_string(gait) + " (from " + gait_origin + "); " +
                  (gait == Gait::Wave ? "wave-gait motion takes vx, vy and wz" : "FTL motion takes speed and heading") +
                  " (to change the gait, reset first: {\"t\": T, \"reset\": true, \"gait\": \"" +
                  (wave ? "wave" : "ftl") + "\"})");
        in.kind = DriverInput::Kind::Motion;
        in.gait = gait;
        if (wave) {
          const char* units[] = {"m/s", "m/s", "rad/s"};
          double* dst[] = {&in.vx, &in.vy, &in.wz};
          for (int j = 0; j < 3; ++j) {
            const char* k = kWaveKeys[j];
            if (!cmd.contains(k))
              c.fail(at(k), "missing; a wave-gait motion command needs all of vx, vy [m/s] and wz [rad/s]");
            *dst[j] = c.number(at(k), cmd[k], std::string(k) + " is a body rate [" + units[j] + "], a finite number");
          }
        } else {
          const char* units[] = {"m/s", "rad"};
          double* dst[] = {&in.speed, &in.heading};
          for (int j = 0; j < 2; ++j) {
            const char* k = kFtlKeys[j];
            if (!cmd.contains(k))
              c.fail(at(k), "missing; an FTL motion command needs both speed [m/s] and heading [rad]");
            *dst[j] = c.number(at(k), cmd[k], std::string(k) + " [" + units[j] + "] is a finite number");
          }
        }
        break;
      }
      case CmdKind::Stop: {
        if (!c.boolean(at("stop"), cmd["stop"], "true"))
          c.fail(at("stop"),
                 "false is not accepted; a stop command is {\"t\": T, \"stop\": true} "
                 "(to keep moving, leave the command out)");
        in.kind = DriverInput::Kind::Stop;
        in.gait = gait;
        break;
      }
      case CmdKind::Reset: {
        if (!cmd.contains("reset"))
          c.fail(at("gait"),
                 "\"gait\" in a command is accepted only with \"reset\": true (the gait changes only "
                 "through a reset)");
        if (!c.boolean(at("reset"), cmd["reset"], "true"))
          c.fail(at("reset"),
                 "false is not accepted; a reset command is {\"t\": T, \"reset\": true, \"gait\": "
                 "\"wave\"|\"ftl\"|\"creep\"} (gait optional)");
        if (cmd.contains("gait")) {
          gait = c.choice<Gait>(at("gait"), cmd["gait"], kGaitChoices, "a gait");
          gait_origin = "the reset at " + base;
        }
        in.kind = DriverInput::Kind::Reset;
        in.gait = gait;
        break;
      }
    }
    s.commands.push_back(sc);
  }
}

// "a fault is {...}, ... or {...}": the forms of the vocabulary's kinds, for the error messages.
std::string fault_forms() {
  auto g = [](double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", x);
    return std::string(buf);
  };
  std::string plain, with_params, supervisor;
  for (const FaultKindInfo& k : kFaultKinds) {
    if (k.supervisor) supervisor = std::string("{\"t\", \"fault\": \"") + k.name + "\", \"target\": \"supervisor\"}";
    if (k.param_count == 0) {
      plain += (plain.empty() ? "\"" : "|\"") + std::string(k.name) + "\"";
      continue;
    }
    with_params += std::string("{\"t\", \"fault\": \"") + k.name + "\", \"leg\"";
    for (std::size_t p = 0; p < k.param_count; ++p) {
      const FaultParam& par = k.params[p];
      with_params += std::string(", \"") + par.name + "\"";
      if (par.choices) {
        std::string words;
        for (const std::string& w : fault_param_choices(par)) words += (words.empty() ? "\"" : "|\"") + w + "\"";
        with_params += ": " + words;
      } else if (par.integer)
        with_params += par.required ? " (integer)" : " (optional integer)";
      else
        with_params += par.min_exclusive ? ": > " + g(par.min) : ": " + g(par.min) + ".." + g(par.max);
    }
    with_params += "}, ";
  }
  with_params.resize(with_params.size() - 2);  // the last ", "
  return "a fault is {\"t\", \"fault\": " + plain + ", \"leg\": 1..6}, " + with_params + " or " + supervisor;
}

const std::string kFaultForms = fault_forms();

void apply_faults(const Checker& c, const ojson& v, const std::string& field, Scenario& s) {
  using K = ScenarioFault::Kind;
  if (!v.is_array()) c.fail(field, "expected an array of fault objects, got " + describe(v) + "; " + kFaultForms);
  // the kinds and their parameters: the fault vocabulary (asv/fault_kinds.hpp)
  std::vector<std::pair<const char*, const FaultKindInfo*>> kinds;
  std::vector<std::string> keys{"t", "fault", "leg", "target"};
  for (const FaultKindInfo& k : kFaultKinds) {
    kinds.emplace_back(k.name, &k);
    for (std::size_t p = 0; p < k.param_count; ++p)
      if (std::find(keys.begin(), keys.end(), k.params[p].name) == keys.end()) keys.emplace_back(k.params[p].name);
  }
  std::string key_list;
  for (const std::string& k : keys) key_list += (key_list.empty() ? "" : ", ") + k;
  double prev_t = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const ojson& o = v[i];
    const std::string base = element_path(field, i);
    auto at = [&](const std::string& k) { return member_path(base, k); };
    if (!o.is_object()) c.fail(base, "expected a fault object, got " + describe(o) + "; " + kFaultForms);
    for (const auto& kv : o.items())
      if (std::find(keys.begin(), keys.end(), kv.key()) == keys.end())
        c.fail(member_path(base, kv.key()), "unknown key in a fault; accepted keys: " + key_list + "; " + kFaultForms);
    ScenarioFault f;
    f.index = static_cast<int>(i);
    if (!o.contains("t")) c.fail(base, "missing \"t\"; every fault needs t [s], a number >= 0");
    const std::string t_acc = "t is the time the fault is injected [s], a number >= 0 and < duration";
    f.t = c.number(at("t"), o["t"], t_acc);
    if (f.t < 0.0) c.fail(at("t"), num(f.t) + " is negative; " + t_acc);
    if (!(f.t < s.duration))
      c.fail(at("t"), num(f.t) + " is not before the end of the run (" + num(s.duration) + " s); " + t_acc);
    if (f.t < prev_t)
      c.fail(at("t"), num(f.t) + " is less than the previous fault's t (" + num(prev_t) + "); t must not decrease");
    prev_t = f.t;
    if (!o.contains("fault")) c.fail(base, "missing \"fault\"; " + kFaultForms);
    const FaultKindInfo& info = *c.choice<const FaultKindInfo*>(at("fault"), o["fault"], kinds, "a fault");
    f.kind = info.kind;
    if (o.contains("target")) {
      if (!info.supervisor)
        c.fail(at("target"), "\"target\" is accepted only with \"fault\": \"kill\"; " + kFaultForms);
      if (!o["target"].is_string() || o["target"].get<std::string>() != "supervisor")
        c.fail(at("target"), "expected \"supervisor\", got " + describe(o["target"]) + "; legs are given with \"leg\"");
      if (o.contains("leg")) c.fail(at("leg"), "give either \"leg\" or \"target\": \"supervisor\", not both");
      f.kind = K::KillSupervisor;
    } else {
      if (!o.contains("leg")) c.fail(base, "missing \"leg\" (1..6); " + kFaultForms);
      const std::string acc = "leg is 1..6 (left 1, 3, 5; right 2, 4, 6; front to rear)";
      const double leg = c.number(at("leg"), o["leg"], acc);
      if (leg != std::floor(leg) || leg < 1 || leg > 6) c.fail(at("leg"), num(leg) + " is not a leg; " + acc);
      f.leg = static_cast<int>(leg);
    }
    // a parameter of another kind: refused, naming the kind it belongs to
    for (const FaultKindInfo& k : kFaultKinds)
      for (std::size_t p = 0; p < k.param_count; ++p) {
        const std::string name = k.params[p].name;
        bool mine = false;
        for (std::size_t q = 0; q < info.param_count; ++q) mine = mine || name == info.params[q].name;
        if (o.contains(name) && !mine)
          c.fail(at(name), "\"" + name + "\" is accepted only with \"fault\": \"" + k.name + "\"; " + kFaultForms);
      }
    for (std::size_t p = 0; p < info.param_count; ++p) {
      const FaultParam& par = info.params[p];
      if (!o.contains(par.name)) {
        if (par.required) c.fail(base, std::string("missing \"") + par.name + "\"; " + par.accepted);
        const std::string name = par.name;  // the ScenarioFault's default (FaultParam::fallback)
        if (name == "duration") f.duration = par.fallback;
        continue;
      }
      if (par.choices) {  // a word: its index
        const std::vector<std::string> words = fault_param_choices(par);
        std::vector<std::pair<const char*, int>> choices;
        for (std::size_t w = 0; w < words.size(); ++w) choices.emplace_back(words[w].c_str(), static_cast<int>(w));
        const std::string what = std::string("a ") + par.name;
        const int index = c.choice<int>(at(par.name), o[par.name], choices, what.c_str());
        if (std::string(par.name) == "joint") f.joint = index;
        continue;
      }
      const double value = c.number(at(par.name), o[par.name], par.accepted);
      const bool below = par.min_exclusive ? !(value > par.min) : !(value >= par.min);
      if (par.integer && (value != std::floor(value) || below || value > par.max))
        c.fail(at(par.name), num(value) + " is not accepted; " + par.accepted);
      if (below || value > par.max) c.fail(at(par.name), num(value) + " is out of range; " + par.accepted);
      const std::string name = par.name;
      if (name == "ms") f.delay_s = value / 1000.0;
      if (name == "fraction") f.fraction = value;
      if (name == "seed") f.seed = static_cast<int64_t>(value);
      if (name == "id") f.can_id = static_cast<int>(value);
      if (name == "duration") f.duration = value;
    }
    s.faults.push_back(f);
  }
}

std::string file_stem(const std::string& path) {
  std::size_t slash = path.find_last_of('/');
  std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  std::size_t dot = base.rfind('.');
  return dot == std::string::npos || dot == 0 ? base : base.substr(0, dot);
}

}  // namespace

std::string sha256_hex(const std::string& bytes) {
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1 ||
      EVP_DigestUpdate(ctx.get(), bytes.data(), bytes.size()) != 1 || EVP_DigestFinal_ex(ctx.get(), md, &len) != 1)
    throw std::runtime_error("sha256: OpenSSL EVP digest failed");
  static const char* hex = "0123456789abcdef";
  std::string out;
  out.reserve(2 * len);
  for (unsigned int i = 0; i < len; ++i) {
    out += hex[md[i] >> 4];
    out += hex[md[i] & 0xf];
  }
  return out;
}

const char* to_string(ScenarioFault::Kind k) { return fault_kind_name(k); }

int64_t Scenario::ticks() const { return std::llround(duration / dt); }

const ScenarioCommand& Scenario::active_command(int64_t k) const {
  if (commands.empty()) throw std::logic_error("Scenario::active_command: the scenario has no commands");
  if (k < 1) k = 1;
  const double t = static_cast<double>(k - 1) * dt + kTimeTolerance;
  auto it = std::upper_bound(commands.begin(), commands.end(), t,
                             [](double tt, const ScenarioCommand& c) { return tt < c.t; });
  return it == commands.begin() ? commands.front() : *(it - 1);
}

nlohmann::json Scenario::options_json() const {
  nlohmann::json j;
  j["scenario"] = path;
  j["sha256"] = sha256;
  j["name"] = name;
  j["description"] = description;
  j["gait"] = to_string(gait);
  j["dt"] = dt;
  j["duration"] = duration;
  j["ticks"] = ticks();
  j["working_volume"] = to_string(working_volume);
  j["min_period"] = min_period;
  j["decel_factors"] = to_string_decel(decel_factors);
  j["period_law"] = to_string(period_law);
  if (steering_law != SteeringLaw::Centroid) j["steering_law"] = to_string(steering_law);
  if (steering_centroid != SteeringCentroid::Footholds)
    j["steering_centroid"] = to_string(steering_centroid);                    // (metadata as they were)
  if (dynamics) j["dynamics"] = true;                                         // only when on (metadata as they were)
  if (swing != SwingProfile::Listing) j["swing_profile"] = to_string(swing);  // only when on (metadata as they were)
  if (zmp.active() || zmp.margin_min != kDefaultZmpMarginMin) {               // only when set (metadata as they were)
    j["decel_law"] = to_string(zmp.decel_law);
    j["stability"] = to_string(zmp.stability);
    j["zmp_margin_min"] = zmp.margin_min;
  }
  j["command_count"] = commands.size();
  nlohmann::json fl = nlohmann::json::array();
  for (const ScenarioFault& f : faults) {
    nlohmann::json o;
    o["t"] = f.t;
    o["fault"] = f.kind == ScenarioFault::Kind::KillSupervisor ? "kill" : to_string(f.kind);
    if (f.kind == ScenarioFault::Kind::KillSupervisor)
      o["target"] = "supervisor";
    else
      o["leg"] = f.leg;
    if (f.kind == ScenarioFault::Kind::Delay) o["ms"] = f.delay_s * 1000.0;
    if (f.kind == ScenarioFault::Kind::Drop) o["fraction"] = f.fraction, o["seed"] = f.seed;
    const FaultKindInfo& info = fault_kind_info(f.kind);
    if (info.leg_bus)  // the CAN kinds: every parameter of the kind, with its effective value
      for (std::size_t p = 0; p < info.param_count; ++p) {
        const FaultParam& par = info.params[p];
        const std::string name = par.name;
        if (name == "joint") o["joint"] = fault_param_choices(par)[static_cast<std::size_t>(f.joint)];
        if (name == "fraction") o["fraction"] = f.fraction;
        if (name == "seed") o["seed"] = f.seed;
        if (name == "id") o["id"] = f.can_id;
        if (name == "duration") o["duration"] = f.duration;
      }
    fl.push_back(o);
  }
  j["faults"] = fl;
  j["auto_restart"] = auto_restart;
  j["restart_backoff"] = restart_backoff;
  j["auto_resume"] = auto_resume;
  if (uses_creep(*this)) j["sequence"] = creep.sequence, j["placing_offset"] = creep.placing_offset;
  if (terrain) j["terrain"] = terrain_json(*terrain);  // (metadata without the key as they were)
  if (leg_bus.on) j["leg_bus"] = {{"topology", leg_bus.topology}, {"bitrate", leg_bus.bitrate}};
  return j;
}

Scenario parse_scenario(const std::string& text, const std::string& path) {
  const json_position::LocatedJson parsed = json_position::parse(text, path);
  if (!parsed.error.empty()) throw ScenarioError(parsed.error);
  const ojson& doc = parsed.root;
  Checker c(path, parsed.lines);
  if (!doc.is_object())
    c.fail("", "expected an object {\"gait\": ..., \"dt\": ..., \"duration\": ..., \"commands\": [...]}, got " +
                   describe(doc));

  for (const auto& kv : doc.items()) {
    bool known = false;
    for (const TopKey& k : kTopKeys) known = known || kv.key() == k.name;
    if (!known) c.fail(member_path("", kv.key()), "unknown key; accepted keys: " + accepted_top_keys());
  }

  Scenario s;
  s.path = path;
  s.name = file_stem(path);
  for (const TopKey& k : kTopKeys) {
    const std::string field = member_path("", k.name);
    if (!doc.contains(k.name)) {
      if (k.required) c.fail(field, std::string("missing required key; accepted: ") + k.accepted);
      continue;
    }
    k.apply(c, doc[k.name], field, s);
  }
  check_creep_keys(c, doc, s);
  if (s.terrain && s.swing != SwingProfile::Listing)
    c.fail(member_path("", "swing_profile"),
           "\"smooth\" is for level ground; with a \"terrain\" the foot touches down by contact on the listing's "
           "path, so only \"listing\" is accepted (docs/dynamics.md \"A smooth swing\")");
  s.sha256 = sha256_hex(text);
  return s;
}

Scenario load_scenario(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw ScenarioError(path + ": cannot open the scenario file: " + std::strerror(errno));
  std::string text;
  char buf[65536];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
  const bool failed = std::ferror(f) != 0;
  const int err = errno;
  std::fclose(f);
  if (failed) throw ScenarioError(path + ": cannot read the scenario file: " + std::strerror(err));
  return parse_scenario(text, path);
}

}  // namespace asv
