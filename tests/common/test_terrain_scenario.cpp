// The scenario key "terrain" (common/scenario.cpp, docs/terrain.md) and the heightfield files (terrain_file.hpp).
#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "asv/scenario.hpp"
#include "scenario_errors.hpp"
#include "asv/terrain_file.hpp"

namespace asv {
namespace {

namespace fs = std::filesystem;

std::string with_terrain(const std::string& terrain) {
  return "{\n  \"gait\": \"wave\",\n  \"dt\": 0.01,\n  \"duration\": 1.0,\n  \"commands\": [{\"t\": 0, \"vx\": 0.5, "
         "\"vy\": 0, \"wz\": 0}],\n  \"terrain\": " +
         terrain + "\n}\n";
}

struct TempDir {
  fs::path path;
  TempDir() {
    char tmpl[] = "/tmp/asv_terrain_XXXXXX";
    path = ::mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path); }
};

TEST(TerrainScenario, NoKeyNoTerrain) {
  const Scenario s = parse_scenario(with_terrain("{\"kind\": \"level\"}"), "x.json");
  ASSERT_TRUE(s.terrain);
  EXPECT_EQ(s.terrain->spec.kind, TerrainSpec::Kind::Level);
  const std::string plain =
      "{\"gait\": \"wave\", \"dt\": 0.01, \"duration\": 1, \"commands\": [{\"t\": 0, \"vx\": 0, \"vy\": 0, \"wz\": "
      "0}]}";
  const Scenario p = parse_scenario(plain, "x.json");
  EXPECT_FALSE(p.terrain);
  EXPECT_FALSE(p.options_json().contains("terrain"));  // the metadata of a scenario without it stay as they were
}

TEST(TerrainScenario, KindsAndTheirKeys) {
  Scenario s = parse_scenario(with_terrain(R"({"kind": "slope", "pitch": 0.1, "roll": -0.05})"), "x.json");
  EXPECT_EQ(s.terrain->spec.kind, TerrainSpec::Kind::Slope);
  EXPECT_EQ(s.terrain->spec.pitch, 0.1);
  EXPECT_EQ(s.terrain->spec.roll, -0.05);
  s = parse_scenario(with_terrain(R"({"kind": "steps", "height": 0.2, "spacing": 1.5, "count": 4})"), "x.json");
  EXPECT_EQ(s.terrain->spec.height, 0.2);
  EXPECT_EQ(s.terrain->spec.spacing, 1.5);
  EXPECT_EQ(s.terrain->spec.start, 3.0);  // the default: ahead of every foot
  EXPECT_EQ(s.terrain->spec.count, 4);
  s = parse_scenario(with_terrain(R"({"kind": "ditches", "width": 0.3, "depth": 0.4, "spacing": 2, "start": 4})"),
                     "x.json");
  EXPECT_EQ(s.terrain->spec.width, 0.3);
  EXPECT_EQ(s.terrain->spec.start, 4.0);
  s = parse_scenario(with_terrain(R"({"kind": "rough", "amplitude": 0.1, "correlation_length": 1.5, "seed": 9,
                                     "rangefinder": {"seed": 3, "range_sigma": 0.01, "period": 0.5}})"),
                     "x.json");
  EXPECT_EQ(s.terrain->spec.seed, 9u);
  EXPECT_EQ(s.terrain->rangefinder.seed, 3u);
  EXPECT_EQ(s.terrain->rangefinder.range_sigma, 0.01);
  EXPECT_EQ(s.terrain->rangefinder.period, 0.5);
  EXPECT_EQ(s.options_json()["terrain"]["kind"], "rough");
  EXPECT_EQ(s.options_json()["terrain"]["seed"], 9);
}

TEST(TerrainScenario, ErrorsNameTheFileLineAndField) {
  EXPECT_EQ(error_of(with_terrain(R"({"kind": "slope", "pitch": 0.3})")),
            "scenarios/x.json:6: terrain.pitch: 0.3 is out of range; pitch is the rise along earth +x, an angle [rad] "
            "of at most 15 deg (0.2618) either way");
  EXPECT_EQ(error_of(with_terrain(R"({"kind": "hills"})")),
            "scenarios/x.json:6: terrain.kind: \"hills\" is not a terrain kind; accepted: \"level\", \"slope\", "
            "\"steps\", \"ditches\", \"rough\", \"heightfield\"");
  EXPECT_HAS(error_of(with_terrain(R"({"pitch": 0.1})")), "scenarios/x.json:6: terrain: missing \"kind\"");
  EXPECT_HAS(error_of(with_terrain(R"({"kind": "steps", "spacing": 1})")),
             "terrain: missing \"height\" (terrain \"steps\"); height is each riser [m]");
  EXPECT_HAS(error_of(with_terrain(R"({"kind": "level", "height": 0.2})")),
             "terrain.height: accepted only with \"kind\": \"steps\"; the keys of \"level\": none");
  EXPECT_HAS(error_of(with_terrain(R"({"kind": "rough", "amplitude": 0.1, "correlation_length": 1, "seed": 1.5})")),
             "terrain.seed: 1.5 is not accepted; seed is an integer 0..2^53");
  EXPECT_HAS(error_of(with_terrain(R"({"kind": "ditches", "width": 1, "depth": 0.4, "spacing": 0.8})")),
             "terrain.spacing: 0.8 is not greater than the width 1");
  EXPECT_HAS(error_of(with_terrain(R"({"kind": "slope", "colour": 1})")),
             "terrain.colour: unknown key in terrain; the keys of \"slope\": \"pitch\", \"roll\"");
  EXPECT_HAS(error_of(with_terrain(R"({"kind": "level", "rangefinder": {"period": 0}})")),
             "terrain.rangefinder.period: 0 is out of range");
  EXPECT_HAS(error_of(with_terrain("[1]")), "scenarios/x.json:6: terrain: expected an object {\"kind\"");
}

// A 16-bit greyscale PNG of w x h pixels, value(c, r).
template <class F>
void write_png16(const fs::path& p, int w, int h, F value) {
  std::FILE* f = std::fopen(p.c_str(), "wb");
  ASSERT_TRUE(f);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  png_init_io(png, f);
  png_set_IHDR(png, info, w, h, 16, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  std::vector<unsigned char> row(2 * w);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const unsigned v = value(c, r);
      row[2 * c] = static_cast<unsigned char>(v >> 8), row[2 * c + 1] = static_cast<unsigned char>(v & 0xff);
    }
    png_write_row(png, row.data());
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(f);
}

TEST(TerrainScenario, HeightfieldFromPngWithScaleOffsetAndOrientation) {
  TempDir d;
  // 1001 x 1001 samples at 0.1 m: 100 m x 100 m; the value rises along +x (columns) and the top row is +y
  write_png16(d.path / "course.png", 1001, 1001, [](int c, int r) { return c == 0 && r == 0 ? 65535u : c * 60u; });
  const std::string text =
      with_terrain(R"({"kind": "heightfield", "file": "course.png", "resolution": 0.1, "scale": 2, "offset": -0.5})");
  const Scenario s = parse_scenario(text, (d.path / "x.json").string());
  ASSERT_TRUE(s.terrain);
  const HeightGrid& g = *s.terrain->spec.grid;
  EXPECT_EQ(g.nx, 1001);
  EXPECT_EQ(g.ny, 1001);
  EXPECT_DOUBLE_EQ(g.origin_x, -50.0);  // centred on the earth origin
  const Terrain t(s.terrain->spec);
  EXPECT_NEAR(t.height(-50.0 + 0.1 * 500, 0.0), -0.5 + 2.0 * 500 * 60 / 65535.0, 1e-6);
  EXPECT_NEAR(t.height(-50.0, 50.0), 1.5, 1e-6);  // the top-left pixel (65535): the corner with the largest y
  EXPECT_NEAR(t.height(-50.0, -50.0), -0.5, 1e-6);
  EXPECT_EQ(s.terrain->file_sha256.size(), 64u);
  // too small a course, and a damaged file: the file's own message under the field
  write_png16(d.path / "small.png", 500, 1001, [](int, int) { return 0u; });
  EXPECT_HAS(error_of(with_terrain(R"({"kind": "heightfield", "file": "small.png", "resolution": 0.1})"),
                      (d.path / "x.json").string()),
             "terrain.file: " + (d.path / "small.png").string() + ": 500 x 1001 samples at 0.1 m cover 49.9");
  EXPECT_HAS(error_of(with_terrain(R"({"kind": "heightfield", "file": "small.png", "resolution": 0.1})"),
                      (d.path / "x.json").string()),
             "m x 100 m; a heightfield course is at least 100 m x 100 m (1001 samples a side at this resolution)");
  std::ofstream(d.path / "bad.png") << "not a png";
  EXPECT_HAS(error_of(with_terrain(R"({"kind": "heightfield", "file": "bad.png", "resolution": 0.1})"),
                      (d.path / "x.json").string()),
             "bad.png: not a PNG file");
  EXPECT_HAS(error_of(with_terrain(R"({"kind": "heightfield", "file": "course.png", "resolution": 0.2})"),
                      (d.path / "x.json").string()),
             "terrain.resolution: 0.2 is out of range; resolution is the sample spacing [m], a number > 0 and <= 0.1");
}

TEST(TerrainScenario, HeightfieldFromCsvWithAnOrigin) {
  TempDir d;
  {
    std::ofstream f(d.path / "course.csv");
    for (int r = 0; r < 1001; ++r) {
      const std::string v = std::to_string(0.001 * (1000 - r));  // the first line is the largest y
      for (int c = 0; c < 1001; ++c) f << (c ? "," : "") << v;
      f << "\n";
    }
  }
  const std::string json = (d.path / "x.json").string();
  const Scenario s = parse_scenario(
      with_terrain(R"({"kind": "heightfield", "file": "course.csv", "resolution": 0.1, "origin": [-10, -20]})"), json);
  const Terrain t(s.terrain->spec);
  EXPECT_NEAR(t.height(0.0, -20.0), 0.0, 1e-6);
  EXPECT_NEAR(t.height(5.0, -10.0), 0.1, 1e-6);  // 100 samples up y: 0.001 m each
  EXPECT_NEAR(t.height(5.0, 80.0), 1.0, 1e-6);
  EXPECT_HAS(
      error_of(with_terrain(R"({"kind": "heightfield", "file": "course.csv", "resolution": 0.1, "origin": [1]})"),
               json),
      "terrain.origin: expected [x, y]");
  EXPECT_HAS(error_of(with_terrain(R"({"kind": "heightfield", "file": "none.csv", "resolution": 0.1})"), json),
             "terrain.file: " + (d.path / "none.csv").string() + ": cannot open the heightfield file");
}

TEST(TerrainFile, CsvRowsColumnsAndMessages) {
  TempDir d;
  {
    std::ofstream f(d.path / "g.csv");
    f << "1,2,3\n4,5,6\n";
  }
  const HeightGrid g = load_height_grid((d.path / "g.csv").string(), 0.1, 1.0, 0.0);
  EXPECT_EQ(g.nx, 3);
  EXPECT_EQ(g.ny, 2);
  EXPECT_EQ(g.heights[0], 4.0f);  // the last line is the smallest y
  EXPECT_EQ(g.heights[5], 3.0f);
  {
    std::ofstream f(d.path / "bad.csv");
    f << "1,2,3\n4,x,6\n";
  }
  try {
    load_height_grid((d.path / "bad.csv").string(), 0.1, 1.0, 0.0);
    ADD_FAILURE() << "no error";
  } catch (const TerrainFileError& e) {
    EXPECT_HAS(e.what(), "bad.csv:2: column 2: expected a finite number, got \"x,6\"");
  }
  {
    std::ofstream f(d.path / "ragged.csv");
    f << "1,2,3\n4,5\n";
  }
  try {
    load_height_grid((d.path / "ragged.csv").string(), 0.1, 1.0, 0.0);
    ADD_FAILURE() << "no error";
  } catch (const TerrainFileError& e) {
    EXPECT_HAS(e.what(), "ragged.csv:2: 2 columns, but line 1 has 3");
  }
}

}  // namespace
}  // namespace asv
