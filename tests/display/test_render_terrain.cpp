// The terrain in the display (docs/display.md "Terrain"): without a terrain every frame is as before; the true
// terrain is a heightfield shaded by its slope; the elevation map's overlay toggles, its known cells in the palette
// of their height or sigma and its unknown cells in their own colour; the probes' marks where they chose; the scan
// is the rangefinder's own; the support plane is drawn through the supporting feet.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "asv/leg_kinematics.hpp"
#include "asv/render/renderer.hpp"
#include "asv/render/terrain_scene.hpp"
#include "asv/working_volume.hpp"

using namespace asv;
using namespace asv::render;

namespace {
constexpr int W = 640, H = 360;

// The top view without shadows and panels: the overlays' pixels alone on the terrain.
RenderOptions plain_top(int width = W, int height = H) {
  RenderOptions o;
  o.width = width, o.height = height;
  o.view = ViewMode::Top;
  o.shadows = false, o.panels = false;
  return o;
}

// Standing at (x0, 0) with the feet on the ground z = `ground(x, y)`: every foot at its volume's centre, legs 2 and 3
// in the air 0.3 m up.
template <class G>
SceneState standing(double x0, G ground) {
  SceneState s;
  s.have_body = true;
  s.body.tick = 1;
  s.body.t = 0.01;
  s.body.dt = 0.01;
  s.body.gait = 1;
  s.body.position[0] = x0;
  s.body.position[2] = 1.6;
  s.body.period = 1e6;
  s.body.stability_margin = 0.3;
  for (int leg = 1; leg <= 6; ++leg) {
    leg_state_t& l = s.legs[size_t(leg - 1)];
    const WorkingVolume v = constrained_working_volume(leg);
    const bool air = leg == 2 || leg == 3;
    const double ex = x0 + v.x.center, ey = v.y.center;
    const Vec3 fb(v.x.center, v.y.center, ground(ex, ey) - 1.6 + (air ? 0.3 : 0.0));
    const LegSolution sol = solve_leg(leg, fb, v);
    l.leg = int8_t(leg);
    l.tick = 1;
    l.sub_phase = air ? leg_state_t::SUB_TRANSFER : leg_state_t::SUB_SUPPORT;
    for (int k = 0; k < 3; ++k) l.foot_body[k] = fb[k];
    l.foot_earth[0] = ex, l.foot_earth[1] = ey, l.foot_earth[2] = fb.z() + 1.6;
    l.d1 = sol.q.d1, l.d2 = sol.q.d2, l.theta = sol.q.theta;
    l.linkage_closed = sol.link.has_value();
    if (sol.link) {
      l.alpha = sol.link->alpha, l.gamma = sol.link->gamma;
      for (int k = 0; k < 3; ++k) l.knee[k] = sol.link->knee[k];
    }
    for (double& f : l.foothold) f = std::nan("");
    s.have_leg[size_t(leg - 1)] = true;
  }
  return s;
}
SceneState standing_level() {
  return standing(0.0, [](double, double) { return 0.0; });
}

std::vector<uint8_t> frame(Renderer& r, const SceneState& s) {
  const uint8_t* p = r.render(s);
  return std::vector<uint8_t>(p, p + size_t(r.width()) * r.height() * 4);
}

const uint8_t* pixel(const std::vector<uint8_t>& img, const Camera& cam, const Vec3& p) {
  const auto q = cam.project(p);
  if (!q) return nullptr;
  const int x = int(q->x()), y = int(q->y());
  if (x < 0 || y < 0 || x >= cam.width || y >= cam.height) return nullptr;
  return img.data() + (size_t(y) * cam.width + x) * 4;
}

bool near(const uint8_t* p, Rgb8 c, int tol = 6) {
  return p && std::abs(p[0] - c.r) <= tol && std::abs(p[1] - c.g) <= tol && std::abs(p[2] - c.b) <= tol;
}

int count_near(const std::vector<uint8_t>& img, Rgb8 c, int tol = 6) {
  int n = 0;
  for (size_t i = 0; i + 3 < img.size(); i += 4) n += near(img.data() + i, c, tol);
  return n;
}

double luminance(const uint8_t* p) { return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]; }

std::shared_ptr<const Terrain> terrain(TerrainSpec::Kind kind, double pitch = 0.0, double roll = 0.0) {
  TerrainSpec t;
  t.kind = kind;
  t.pitch = pitch, t.roll = roll;
  return std::make_shared<const Terrain>(t);
}

std::string rgb(const uint8_t* p) {
  return p ? std::to_string(p[0]) + "," + std::to_string(p[1]) + "," + std::to_string(p[2]) : "(off the image)";
}
}  // namespace

TEST(TerrainRender, WithoutATerrainEveryFrameIsAsBefore) {
  RenderOptions o;
  o.width = W, o.height = H;
  for (ViewMode v : {ViewMode::Chase, ViewMode::Top}) {
    o.view = v;
    Renderer before(o);
    const SceneState s = standing_level();
    const std::vector<uint8_t> a = frame(before, s);
    // every terrain overlay on, a terrain scene without a terrain, a map or a probe (--scenario without "terrain")
    RenderOptions t = o;
    t.map = MapMode::Height, t.probes = true;
    Renderer after(t);
    const TerrainScene empty;
    SceneState with = s;
    with.terrain = &empty;
    EXPECT_EQ(frame(after, with), a) << to_string(v);
    EXPECT_EQ(frame(after, s), a) << to_string(v);
  }
}

TEST(TerrainRender, TheHeightfieldIsShadedByItsSlope) {
  const RenderOptions o = plain_top();
  Renderer board(o), level(o), down(o), up(o);
  const SceneState s = standing_level();
  const TerrainScene flat(terrain(TerrainSpec::Kind::Level), {});
  const double r = 15.0 * M_PI / 180.0;
  // roll > 0: the ground rises along +y (its face turned away from the light, which comes from +y), < 0: it falls
  const TerrainScene rising(terrain(TerrainSpec::Kind::Slope, 0.0, r), {}),
      falling(terrain(TerrainSpec::Kind::Slope, 0.0, -r), {});
  auto on = [&](const TerrainScene& t) {
    SceneState x = s;
    x.terrain = &t;
    return x;
  };
  const std::vector<uint8_t> ib = frame(board, s), il = frame(level, on(flat)), iu = frame(up, on(rising)),
                             id = frame(down, on(falling));
  const Camera cam = board.camera(s);
  // the middle of four squares of each colour, clear of the vehicle (the camera is the same: the body did not move)
  int checked = 0;
  for (const Vec3& q : {Vec3(-4.5, 2.5, 0), Vec3(-4.5, 3.5, 0), Vec3(5.5, -3.5, 0), Vec3(5.5, -2.5, 0)}) {
    const uint8_t* pb = pixel(ib, cam, q);
    const uint8_t* pl = pixel(il, cam, q);
    const uint8_t* pu = pixel(iu, cam, Vec3(q.x(), q.y(), rising.ground(q.x(), q.y())));
    const uint8_t* pd = pixel(id, cam, Vec3(q.x(), q.y(), falling.ground(q.x(), q.y())));
    ASSERT_TRUE(pb && pl && pu && pd);
    // level: 0.85 of the board's colour; the shading of a face of normal n: 0.85 (0.3 + 0.7 max(0, n.L) / L_z)
    const Vec3 l = Vec3(-0.40, 0.60, 0.95).normalized();
    auto f = [&](double roll) {
      const Vec3 n(0.0, -std::sin(roll), std::cos(roll));
      return std::min(1.0, 0.85 * (0.3 + 0.7 * std::max(0.0, n.dot(l)) / l.z()));
    };
    EXPECT_NEAR(luminance(pl) / luminance(pb), 0.85, 0.02) << rgb(pl) << " " << rgb(pb);
    EXPECT_NEAR(luminance(pu) / luminance(pb), f(r), 0.02) << rgb(pu);
    EXPECT_NEAR(luminance(pd) / luminance(pb), f(-r), 0.02) << rgb(pd);
    EXPECT_LT(luminance(pu), luminance(pl) - 15.0 * luminance(pb) / 255.0);
    EXPECT_GT(luminance(pd), luminance(pl) + 10.0 * luminance(pb) / 255.0);
    ++checked;
  }
  EXPECT_EQ(checked, 4);
  // the same scene gives the same image (chunks cached or built again)
  Renderer again(o);
  EXPECT_EQ(frame(again, on(rising)), iu);
  EXPECT_EQ(frame(up, on(rising)), iu);
}

namespace {
// A tile of 32 x 32 cells at tile index (1, -1): x 3.2..6.4, y -3.2..0. Columns ix < 16 known, height 0.01 ix,
// sigma 0.001 ix; the others unknown.
terrain_tile_t test_tile() {
  terrain_tile_t t{};
  t.tick = 20;
  t.scan = 1;
  t.tile_x = 1, t.tile_y = -1;
  t.cell_size = 0.1;
  t.origin[0] = 3.2, t.origin[1] = -3.2;
  for (int iy = 0; iy < 32; ++iy)
    for (int ix = 0; ix < 32; ++ix) {
      const bool known = ix < 16;
      t.height[iy][ix] = known ? float(0.01 * ix) : std::nanf("");
      t.sigma[iy][ix] = known ? float(0.001 * ix) : std::nanf("");
      t.hits[iy][ix] = known ? 3 : 0;
      t.known += known;
    }
  return t;
}
Vec3 cell_centre(int ix, int iy, double z) { return Vec3(3.2 + 0.1 * ix + 0.05, -3.2 + 0.1 * iy + 0.05, z); }
}  // namespace

TEST(TerrainRender, TheMapOverlayTogglesAndShowsUnknownCells) {
  const RenderOptions o = plain_top(1280, 720);
  TerrainScene ts(terrain(TerrainSpec::Kind::Level), {});
  terrain_tile_t bad = test_tile();
  bad.origin[0] = 3.0;  // not the corner of its tile index
  EXPECT_FALSE(ts.tile(bad));
  ASSERT_TRUE(ts.tile(test_tile()));
  EXPECT_DOUBLE_EQ(ts.map_lo(), 0.0);
  EXPECT_NEAR(ts.map_hi(), 0.15, 1e-6);
  SceneState s = standing_level();
  s.terrain = &ts;
  Renderer off(o);
  RenderOptions oh = o, os = o;
  oh.map = MapMode::Height, os.map = MapMode::Sigma;
  Renderer rh(oh), rs(os);
  const std::vector<uint8_t> i_off = frame(off, s), i_h = frame(rh, s), i_s = frame(rs, s);
  const Camera cam = off.camera(s);
  for (const int ix : {0, 5, 10, 15}) {
    const double h = 0.01 * ix;
    const Vec3 p = cell_centre(ix, 16, h + 0.03);
    const Rgb8 want_h = map_palette(h / 0.15), want_s = map_palette(0.001 * ix / kMapSigmaFull);
    EXPECT_TRUE(near(pixel(i_h, cam, p), want_h, 3)) << "ix " << ix << ": " << rgb(pixel(i_h, cam, p));
    EXPECT_TRUE(near(pixel(i_s, cam, p), want_s, 3)) << "ix " << ix << ": " << rgb(pixel(i_s, cam, p));
    EXPECT_FALSE(near(pixel(i_off, cam, p), want_h, 3)) << "ix " << ix;
  }
  // unknown cells in their colour, only with the overlay
  for (const int ix : {17, 24, 31}) {
    const Vec3 p = cell_centre(ix, 8, 0.03);
    EXPECT_TRUE(near(pixel(i_h, cam, p), kMapUnknown, 2)) << rgb(pixel(i_h, cam, p));
    EXPECT_TRUE(near(pixel(i_s, cam, p), kMapUnknown, 2));
  }
  EXPECT_EQ(count_near(i_off, kMapUnknown, 2), 0);
  // the tile's 16 x 32 unknown cells at about 16 px per 0.1 m... (top view, 1280x720): thousands of pixels
  EXPECT_GT(count_near(i_h, kMapUnknown, 2), 5000);
  // a reset (the tick does not grow) forgets the map
  body_state_t b = s.body;
  ts.body(b);
  b.tick = 1;
  ts.body(b);
  EXPECT_TRUE(ts.tiles().empty());
}

TEST(TerrainRender, ProbesAreMarkedWhereTheyChose) {
  const RenderOptions o = plain_top(1280, 720);
  TerrainScene ts(terrain(TerrainSpec::Kind::Level), {});
  foothold_probe_t a{}, b{};
  a.leg = 1, a.found = true, a.nominal[0] = 4.0, a.nominal[1] = 2.0, a.chosen[0] = 4.25, a.chosen[1] = 2.1;
  b.leg = 3, b.found = false, b.nominal[0] = -4.0, b.nominal[1] = 2.5, b.chosen[0] = -4.0, b.chosen[1] = 2.5;
  ASSERT_TRUE(ts.probe(a));
  ASSERT_TRUE(ts.probe(b));
  foothold_probe_t bad = a;
  bad.leg = 7;
  EXPECT_FALSE(ts.probe(bad));
  SceneState s = standing_level();
  s.terrain = &ts;
  RenderOptions op = o;
  op.probes = true;
  Renderer off(o), on(op);
  const std::vector<uint8_t> i_off = frame(off, s), i_on = frame(on, s);
  const Camera cam = on.camera(s);
  EXPECT_TRUE(near(pixel(i_on, cam, Vec3(4.25, 2.1, 0.03)), kProbeFound)) << rgb(pixel(i_on, cam, Vec3(4.25, 2.1, 0)));
  EXPECT_TRUE(near(pixel(i_on, cam, Vec3(-4.0, 2.5, 0.03)), kProbeNone));
  // the nominal point's ring (radius 0.13 .. 0.18 m) on the side away from the chosen point
  EXPECT_TRUE(near(pixel(i_on, cam, Vec3(4.0 - 0.155, 2.0, 0.03)), kProbeNominal));
  for (Rgb8 c : {kProbeFound, kProbeNone, kProbeNominal}) EXPECT_EQ(count_near(i_off, c), 0);
}

TEST(TerrainRender, TheScanIsTheRangefindersOwnCastFromTheScanTicksPose) {
  const auto truth = terrain(TerrainSpec::Kind::Slope, 0.1, 0.0);
  RangefinderConfig cfg;
  cfg.seed = 7;
  TerrainScene ts(truth, cfg);
  SceneState s = standing(0.0, [&](double x, double y) { return truth->height(x, y); });
  s.body.dt = 0.01;
  EXPECT_EQ(ts.scan(), nullptr);
  for (int64_t k = 1; k <= 25; ++k) {  // a scan every 20 ticks (0.2 s)
    s.body.tick = k;
    s.body.position[0] = 0.01 * double(k);
    ts.body(s.body);
  }
  ASSERT_NE(ts.scan(), nullptr);
  EXPECT_EQ(ts.scan_tick(), 20);
  Pose pose;
  pose.position = Vec3(0.2, 0.0, 1.6);
  const RangeScan want = Rangefinder(cfg).scan(pose, *truth, 20);
  const RangeScan& got = *ts.scan();
  ASSERT_EQ(got.rays.size(), want.rays.size());
  EXPECT_EQ(got.hits, want.hits);
  EXPECT_GT(got.hits, 4000);
  for (size_t i = 0; i < got.rays.size(); i += 97) EXPECT_EQ(got.rays[i].point, want.rays[i].point) << i;
  const RenderOptions o = plain_top();
  RenderOptions os = o;
  os.scan = true;
  Renderer off(o), on(os);
  s.terrain = &ts;
  const std::vector<uint8_t> i_off = frame(off, s), i_on = frame(on, s);
  EXPECT_EQ(count_near(i_off, kScan, 10), 0);
  EXPECT_GT(count_near(i_on, kScan, 10), 1000);
  const Camera cam = on.camera(s);
  int at = 0, n = 0;
  for (size_t i = 0; i < got.rays.size(); i += 61)
    if (got.rays[i].hit) {
      const Vec3 p = got.rays[i].point + Vec3(0, 0, 0.04);
      if (!pixel(i_on, cam, p)) continue;
      ++n;
      at += near(pixel(i_on, cam, p), kScan, 10);
    }
  ASSERT_GT(n, 20);
  EXPECT_GT(at, n * 8 / 10) << at << " of " << n;  // (a few hidden under the cab)
}

TEST(TerrainRender, TheSupportPlaneIsDrawnThroughTheSupportingFeet) {
  const auto truth = terrain(TerrainSpec::Kind::Slope, 0.15, 0.05);
  const TerrainScene ts(truth, {});
  SceneState s = standing(0.0, [&](double x, double y) { return truth->height(x, y); });
  s.terrain = &ts;
  const RenderOptions o = plain_top();
  RenderOptions op = o;
  op.support_plane = true;
  Renderer off(o), on(op);
  const std::vector<uint8_t> i_off = frame(off, s), i_on = frame(on, s);
  EXPECT_EQ(count_near(i_off, kSupportPlane, 4), 0);
  EXPECT_GT(count_near(i_on, kSupportPlane, 4), 200);
  // its outline's corner at the feet's extent + 0.3 m, on the slope (the plane through the feet is the slope's)
  double x1 = -1e9, y1 = -1e9;
  for (const leg_state_t& l : s.legs) x1 = std::max(x1, l.foot_earth[0]), y1 = std::max(y1, l.foot_earth[1]);
  const Camera cam = on.camera(s);
  const Vec3 corner(x1 + 0.3, y1 + 0.3, truth->height(x1 + 0.3, y1 + 0.3) + 0.01);
  const auto q = cam.project(corner);
  ASSERT_TRUE(q);
  int hit = 0;
  for (int dy = -2; dy <= 2; ++dy)
    for (int dx = -2; dx <= 2; ++dx) {
      const int x = int(q->x()) + dx, y = int(q->y()) + dy;
      hit += near(i_on.data() + (size_t(y) * W + x) * 4, kSupportPlane, 4);
    }
  EXPECT_GT(hit, 0);
}
