// asv_terrain_heights: the true terrain's heights on a regular grid, for plots (tools/asvctl/plot_trace.py draws a
// run's terrain contours with it; docs/display.md "Terrain"). The terrain comes from a scenario file or from a
// trace's metadata (TRACE.csv.json: its "terrain" object, read back through the scenario parser; a heightfield
// through the scenario file the metadata names, whose SHA-256 must still match), and the heights from core's
// Terrain::height: the plots never evaluate a terrain of their own.
//
//   asv_terrain_heights (--scenario F.json | --metadata TRACE.csv.json) --x0 X --x1 X --y0 Y --y1 Y --step S
//
// Output (stdout): "kind KIND", "grid NX NY X0 Y0 STEP", then NY lines of NX heights [m], row j at y = Y0 + j*STEP,
// column i at x = X0 + i*STEP. Exit status: 0 ok, 2 bad input (the message names the file and what is wrong);
// "kind none" and no grid for a run without a terrain.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "asv/cli.hpp"
#include "asv/scenario.hpp"

using namespace asv;

namespace {
int fail(const std::string& m) {
  std::fprintf(stderr, "asv_terrain_heights: %s\n", m.c_str());
  return 2;
}

// The terrain of a trace's metadata (the run's options: "terrain", docs/terrain.md; "scenario", "sha256").
std::optional<TerrainSpec> from_metadata(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ScenarioError(path + ": cannot read");
  nlohmann::json m;
  try {
    in >> m;
  } catch (const std::exception& e) {
    throw ScenarioError(path + ": not JSON: " + e.what());
  }
  // the scenario's options are the metadata's "scenario" object (docs/trace_format.md)
  const nlohmann::json* opts = nullptr;
  for (const char* k : {"scenario", "options"})
    if (m.contains(k) && m[k].is_object() && m[k].contains("terrain")) opts = &m[k];
  if (!opts) return std::nullopt;
  const nlohmann::json t = (*opts)["terrain"];
  if (!t.is_object() || !t.contains("kind")) throw ScenarioError(path + ": terrain: expected an object with a kind");
  if (t["kind"] == "heightfield") {  // the samples are in the file: the scenario that names it, unchanged
    std::string scen = opts->value("scenario", std::string());
    if (scen.empty()) throw ScenarioError(path + ": terrain: a heightfield, and the metadata name no scenario file");
    if (scen[0] != '/' && !std::ifstream(scen)) {  // relative to where the run was started, or to the metadata
      const size_t slash = path.rfind('/');
      if (slash != std::string::npos) scen = path.substr(0, slash + 1) + scen;
    }
    const Scenario s = load_scenario(scen);
    const std::string sha = opts->value("sha256", std::string());
    if (!sha.empty() && sha != s.sha256)
      throw ScenarioError(path + ": scenario " + scen + " has changed since the run (SHA-256 " + s.sha256 +
                          ", the run's " + sha + ")");
    if (!s.terrain) throw ScenarioError(scen + ": has no terrain (the run had one)");
    return s.terrain->spec;
  }
  // the analytic kinds: the recorded object is a valid "terrain" key (the rangefinder's keys included)
  nlohmann::json scen{
      {"gait", "wave"}, {"dt", 0.01}, {"duration", 0.01}, {"commands", {{{"t", 0}, {"stop", true}}}}, {"terrain", t}};
  const Scenario s = parse_scenario(scen.dump(), path + " (terrain)");
  return s.terrain->spec;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"the true terrain's heights on a grid (core's Terrain), for plots", "asv_terrain_heights"};
  std::string scenario, metadata;
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0, step = 0.1;
  app.add_option("--scenario", scenario, "a scenario file with a \"terrain\"");
  app.add_option("--metadata", metadata, "a trace's metadata (TRACE.csv.json)");
  app.add_option("--x0", x0, "grid: lowest x [m]")->required();
  app.add_option("--x1", x1, "grid: highest x [m]")->required();
  app.add_option("--y0", y0, "grid: lowest y [m]")->required();
  app.add_option("--y1", y1, "grid: highest y [m]")->required();
  app.add_option("--step", step, "grid spacing [m]")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (scenario.empty() == metadata.empty()) return fail("give one of --scenario F.json or --metadata TRACE.csv.json");
  if (!(std::isfinite(x0) && std::isfinite(x1) && std::isfinite(y0) && std::isfinite(y1) && x1 >= x0 && y1 >= y0))
    return fail("--x0 .. --x1, --y0 .. --y1: expected finite ranges with x0 <= x1 and y0 <= y1");
  if (!(step > 0.0)) return fail("--step must be > 0 [m]");
  const double nxd = std::floor((x1 - x0) / step + 1e-9) + 1, nyd = std::floor((y1 - y0) / step + 1e-9) + 1;
  if (nxd * nyd > 4e6) return fail("the grid has more than 4,000,000 points: take a larger --step");
  std::optional<TerrainSpec> spec;
  try {
    if (!scenario.empty()) {
      const Scenario s = load_scenario(scenario);
      if (s.terrain) spec = s.terrain->spec;
    } else {
      spec = from_metadata(metadata);
    }
  } catch (const ScenarioError& e) {
    return fail(e.what());
  }
  if (!spec) {
    std::printf("kind none\n");
    return 0;
  }
  const Terrain terrain(*spec);
  const int nx = int(nxd), ny = int(nyd);
  std::printf("kind %s\ngrid %d %d %.17g %.17g %.17g\n", to_string(spec->kind), nx, ny, x0, y0, step);
  std::string line;
  char buf[32];
  for (int j = 0; j < ny; ++j) {
    line.clear();
    for (int i = 0; i < nx; ++i) {
      std::snprintf(buf, sizeof buf, i ? " %.6f" : "%.6f", terrain.height(x0 + i * step, y0 + j * step));
      line += buf;
    }
    line += '\n';
    std::fputs(line.c_str(), stdout);
  }
  return 0;
}
