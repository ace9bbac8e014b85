// The terrain in the display (docs/display.md "Terrain"): the true terrain as a lit heightfield (chunks of 6.4 m in
// three resolutions around the camera's target, each a display list built once from core's Terrain::height), the
// elevation map of TERRAIN_TILE as the legs hold it, the latest scan's hit points, the support plane through the
// supporting feet (core's FittedSupportPlane) and each leg's latest foothold probe.
#include <GL/gl.h>

#include <algorithm>
#include <utility>
#include <cmath>
#include <vector>

#include "asv/support_plane.hpp"
#include "terrain_cache.hpp"

namespace asv::render {

namespace {
constexpr double kChunk = 6.4;  // a chunk's side [m]
// cells of a chunk along x and y at each level (0: within 6.4 m of the camera's target, 1: 19.2 m, 2: 72 m): the
// finest the terrain needs and no finer, since a plane is exact at any resolution and the steps' and the ditches'
// heights depend on x alone (their edges on the 0.1 m lattice are exact with one cell along y)
std::pair<int, int> chunk_cells(const TerrainSpec& t, int level) {
  constexpr int kFine[3] = {64, 8, 2};  // 0.1 m, 0.8 m, 3.2 m
  switch (t.kind) {
    case TerrainSpec::Kind::Level:
    case TerrainSpec::Kind::Slope:
      return {1, 1};
    case TerrainSpec::Kind::Steps:
    case TerrainSpec::Kind::Ditches:
      return {kFine[level], 1};
    case TerrainSpec::Kind::Rough: {  // at least 6 cells per correlation length near, 0.1 m at the finest
      int n = kFine[level];
      while (n > kFine[level] / 8 && n > 1 && kChunk / (n / 2) <= t.correlation_length / 6.0) n /= 2;
      return {n, n};
    }
    case TerrainSpec::Kind::Heightfield:
      break;
  }
  return {kFine[level], kFine[level]};
}
constexpr double kLevelReach[3] = {6.4, 19.2, 72.0};  // a chunk whose centre is within this (max norm) of the target
constexpr double kSkirt = 0.5;                        // the skirt under a chunk's edges (hides cracks between levels)
constexpr int64_t kEvictAfter = 300;                  // frames a chunk is kept without being drawn
constexpr double kMapLift = 0.03, kScanLift = 0.04;   // above the map's height / the hit point [m]

// The brightness of a face of normal n: 0.85 of the board's colours for a level face, up to 1 toward the light,
// down to 0.26 away from it.
float shade(const Vec3& n) {
  const Vec3& l = light_direction();
  const double r = std::max(0.0, n.dot(l)) / l.z();
  return float(std::clamp(0.85 * (0.3 + 0.7 * r), 0.0, 1.0));
}

void vertex(const Vec3& p) {
  glTexCoord2d(p.x() / 2.0, p.y() / 2.0);  // the board's texture: one tile is 2 x 2 squares of 1 m
  glVertex3d(p.x(), p.y(), p.z());
}

void triangle(const Vec3& a, const Vec3& b, const Vec3& c) {
  Vec3 n = (b - a).cross(c - a);
  if (n.z() < 0) n = -n;
  const double len = n.norm();
  const float f = shade(len > 0 ? Vec3(n / len) : Vec3::UnitZ());
  glColor3f(f, f, f);
  vertex(a);
  vertex(b);
  vertex(c);
}

TerrainChunk build_chunk(const Terrain& t, int level, int64_t cx, int64_t cy) {
  const auto [nx, ny] = chunk_cells(t.spec(), level);
  const double sx = kChunk / nx, sy = kChunk / ny;
  std::vector<Vec3> p(size_t(nx + 1) * (ny + 1));
  TerrainChunk out;
  out.zmin = 1e300, out.zmax = -1e300;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      // on the lattice of the level (integer times the cell): neighbouring chunks share their edge vertices exactly
      const double x = double(cx * nx + i) * sx, y = double(cy * ny + j) * sy;
      const double z = t.height(x, y);
      p[size_t(j) * (nx + 1) + i] = Vec3(x, y, z);
      out.zmin = std::min(out.zmin, z), out.zmax = std::max(out.zmax, z);
    }
  out.zmin -= kSkirt;
  auto at = [&](int i, int j) -> const Vec3& { return p[size_t(j) * (nx + 1) + i]; };
  out.list = glGenLists(1);
  glNewList(out.list, GL_COMPILE);
  glBegin(GL_TRIANGLES);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      triangle(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      triangle(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  // skirts: vertical strips down from the four edges
  const float f = 0.6f * shade(Vec3::UnitZ());
  glColor3f(f, f, f);
  auto skirt = [&](const Vec3& a, const Vec3& b) {
    const Vec3 a0 = a - Vec3(0, 0, kSkirt), b0 = b - Vec3(0, 0, kSkirt);
    vertex(a), vertex(b), vertex(b0);
    vertex(a), vertex(b0), vertex(a0);
  };
  for (int k = 0; k < nx; ++k) {
    skirt(at(k, 0), at(k + 1, 0));
    skirt(at(k, ny), at(k + 1, ny));
  }
  for (int k = 0; k < ny; ++k) {
    skirt(at(0, k), at(0, k + 1));
    skirt(at(nx, k), at(nx, k + 1));
  }
  glEnd();
  glEndList();
  return out;
}

// Whether the box is outside the view (all corners beyond one clip plane).
bool outside(const Mat4& vp, double x0, double y0, double z0, double x1, double y1, double z1) {
  Eigen::Vector4d c[8];
  int k = 0;
  for (const double x : {x0, x1})
    for (const double y : {y0, y1})
      for (const double z : {z0, z1}) c[k++] = vp * Eigen::Vector4d(x, y, z, 1.0);
  for (int axis = 0; axis < 3; ++axis)
    for (const double sgn : {-1.0, 1.0}) {
      bool all = true;
      for (const auto& v : c)
        if (sgn * v[axis] <= v[3]) {
          all = false;
          break;
        }
      if (all) return true;
    }
  return false;
}

Rgb8 lerp(Rgb8 a, Rgb8 b, double t) {
  auto m = [t](uint8_t x, uint8_t y) { return uint8_t(std::lround(x + (double(y) - x) * t)); };
  return {m(a.r, b.r), m(a.g, b.g), m(a.b, b.b)};
}

void gl_rgb(Rgb8 c, float a = 1.f) { glColor4f(c.r / 255.f, c.g / 255.f, c.b / 255.f, a); }
}  // namespace

const Vec3& light_direction() {
  static const Vec3 l = Vec3(-0.40, 0.60, 0.95).normalized();
  return l;
}

Rgb8 map_palette(double u) {
  static const Rgb8 stops[5] = {{40, 40, 210}, {0, 170, 230}, {40, 190, 60}, {240, 220, 0}, {220, 40, 20}};
  if (!(u > 0.0)) return stops[0];
  if (u >= 1.0) return stops[4];
  const double s = u * 4.0;
  const int i = std::min(3, int(s));
  return lerp(stops[i], stops[i + 1], s - i);
}

SupportPlane support_plane_of(const SceneState& s) {
  PerLeg<Vec3> feet{};
  PerLeg<bool> supporting{};
  for (int i = 0; i < 6; ++i) {
    const leg_state_t& l = s.legs[size_t(i)];
    const bool ok = s.have_leg[size_t(i)] && std::isfinite(l.foot_earth[0]) && std::isfinite(l.foot_earth[1]) &&
                    std::isfinite(l.foot_earth[2]);
    feet[size_t(i)] = ok ? Vec3(l.foot_earth[0], l.foot_earth[1], l.foot_earth[2]) : Vec3::Zero();
    supporting[size_t(i)] = ok && l.sub_phase == leg_state_t::SUB_SUPPORT;
  }
  return FittedSupportPlane().estimate(feet, supporting);
}

double plane_z(const SupportPlane& p, double x, double y) { return -(p.a * x + p.b * y + p.d) / p.c; }

Renderer::TerrainCache::~TerrainCache() {
  clear_chunks();
  clear_tiles();
}

namespace {
// Deletes the GL display list of every entry of a cache (chunks, tiles) that `drop` names, and the entry.
template <class Cache, class Drop>
void drop_lists(Cache& cache, Drop drop) {
  for (auto it = cache.begin(); it != cache.end();)
    if (drop(*it)) {
      glDeleteLists(it->second.list, 1);
      it = cache.erase(it);
    } else {
      ++it;
    }
}
}  // namespace

void Renderer::TerrainCache::clear_chunks() {
  drop_lists(chunks, [](const auto&) { return true; });
}

void Renderer::TerrainCache::clear_tiles() {
  drop_lists(tiles, [](const auto&) { return true; });
}

double Renderer::overlay_z(const SceneState& s, double x, double y, double level, double lift, bool on_ground) const {
  if (!s.terrain || !s.terrain->truth()) return level;
  if (on_ground) return s.terrain->ground(x, y) + lift;
  return plane_z(support_plane_of(s), x, y) + lift;
}

void Renderer::draw_terrain(const Camera& cam, const Terrain& t) {
  TerrainCache& tc = *tcache_;
  if (tc.terrain != &t) {
    tc.clear_chunks();
    tc.terrain = &t;
  }
  ++tc.frame;
  ground_fog(true);
  glEnable(GL_TEXTURE_2D);
  glBindTexture(GL_TEXTURE_2D, ground_.texture);
  glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
  glDisable(GL_CULL_FACE);
  const Mat4 vp = cam.view_projection();
  const double cx = cam.target.x(), cy = cam.target.y(), reach = kLevelReach[2];
  const int64_t i0 = int64_t(std::floor((cx - reach) / kChunk)), i1 = int64_t(std::floor((cx + reach) / kChunk));
  const int64_t j0 = int64_t(std::floor((cy - reach) / kChunk)), j1 = int64_t(std::floor((cy + reach) / kChunk));
  for (int64_t j = j0; j <= j1; ++j)
    for (int64_t i = i0; i <= i1; ++i) {
      const double x0 = double(i) * kChunk, y0 = double(j) * kChunk;
      const double d = std::max(std::fabs(x0 + 0.5 * kChunk - cx), std::fabs(y0 + 0.5 * kChunk - cy));
      int level = 0;
      while (level < 3 && d > kLevelReach[level]) ++level;
      if (level == 3) continue;
      auto it = tc.chunks.find({level, i, j});
      if (it == tc.chunks.end())
        it = tc.chunks.emplace(std::make_tuple(level, i, j), build_chunk(t, level, i, j)).first;
      TerrainCache::Chunk& ch = it->second;
      ch.used = tc.frame;
      if (outside(vp, x0, y0, ch.zmin, x0 + kChunk, y0 + kChunk, ch.zmax)) continue;
      glCallList(ch.list);
    }
  drop_lists(tc.chunks, [&](const auto& kv) { return kv.second.used < tc.frame - kEvictAfter; });
  glEnable(GL_CULL_FACE);
  glDisable(GL_TEXTURE_2D);
  ground_fog(false);
}

// The map as the legs hold it: every cell of a held tile, a known one at its height in the palette (by height from
// the map's lowest to its highest known cell, or by sigma), an unknown one in kMapUnknown at the ground's height.
void Renderer::draw_map(const SceneState& s) {
  const TerrainScene& ts = *s.terrain;
  TerrainCache& tc = *tcache_;
  double lo = ts.map_lo(), hi = ts.map_hi();
  if (hi - lo < 0.05) {  // a level map: a span of 5 cm about its height
    const double m = lo <= hi ? 0.5 * (lo + hi) : 0.0;
    lo = m - 0.025, hi = m + 0.025;
  }
  if (tc.map_of != &ts || (opt_.map == MapMode::Height && (lo != tc.map_lo || hi != tc.map_hi))) {
    tc.clear_tiles();
    tc.map_of = &ts;
    tc.map_lo = lo, tc.map_hi = hi;
  }
  drop_lists(tc.tiles, [&](const auto& kv) { return !ts.tiles().count(kv.first); });  // a reset: tiles no longer held
  glDisable(GL_LIGHTING);
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(-1.f, -2.f);
  for (const auto& kv : ts.tiles()) {
    TerrainCache::Tile& ct = tc.tiles[kv.first];
    if (ct.list == 0 || ct.version != kv.second.version) {
      if (ct.list == 0) ct.list = glGenLists(1);
      ct.version = kv.second.version;
      const terrain_tile_t& m = kv.second.tile;
      const double c = m.cell_size;
      glNewList(ct.list, GL_COMPILE);
      glBegin(GL_QUADS);
      for (int iy = 0; iy < terrain_tile_t::CELLS; ++iy)
        for (int ix = 0; ix < terrain_tile_t::CELLS; ++ix) {
          const double x0 = m.origin[0] + ix * c, y0 = m.origin[1] + iy * c;
          const float h = m.height[iy][ix];
          const bool known = m.hits[iy][ix] > 0 && std::isfinite(h);
          double z;
          if (known) {
            const double u = opt_.map == MapMode::Sigma ? m.sigma[iy][ix] / kMapSigmaFull : (h - lo) / (hi - lo);
            gl_rgb(map_palette(u));
            z = h + kMapLift;
          } else {
            gl_rgb(kMapUnknown);
            z = ts.ground(x0 + 0.5 * c, y0 + 0.5 * c) + kMapLift;
          }
          glVertex3d(x0, y0, z);
          glVertex3d(x0 + c, y0, z);
          glVertex3d(x0 + c, y0 + c, z);
          glVertex3d(x0, y0 + c, z);
        }
      glEnd();
      glEndList();
    }
    glCallList(ct.list);
  }
  glDisable(GL_POLYGON_OFFSET_FILL);
}

// The latest scan: each hit as a point at its measured place, the footprint's border and the four corner rays.
void Renderer::draw_scan(const SceneState& s) {
  const RangeScan* scan = s.terrain->scan();
  if (!scan) return;
  glDisable(GL_LIGHTING);
  glPointSize(std::max(2.f, float(3.0 * layout_.scale)));
  gl_rgb(kScan);
  glBegin(GL_POINTS);
  for (const RangeReturn& r : scan->rays)
    if (r.hit) glVertex3d(r.point.x(), r.point.y(), r.point.z() + kScanLift);
  glEnd();
  // the rays of the field of view's corners, from the aperture (translucent)
  const int cols = s.terrain->rangefinder_config()->azimuth_samples;
  const int rows = cols > 0 ? int(scan->rays.size()) / cols : 0;
  if (rows * cols != int(scan->rays.size()) || rows < 1) return;
  glEnable(GL_BLEND);
  glLineWidth(std::max(1.f, float(1.5 * layout_.scale)));
  gl_rgb(kScan, 0.6f);
  glBegin(GL_LINES);
  for (const int k : {0, cols - 1, (rows - 1) * cols, rows * cols - 1}) {
    const RangeReturn& r = scan->rays[size_t(k)];
    const Vec3 end = r.hit ? r.point : scan->origin + 10.0 * r.direction;
    glVertex3d(scan->origin.x(), scan->origin.y(), scan->origin.z());
    glVertex3d(end.x(), end.y(), end.z());
  }
  glEnd();
  glDisable(GL_BLEND);
}

// The support plane (FittedSupportPlane through the supporting feet) over the feet's extent and 0.3 m around it:
// a translucent patch with its outline, and its normal from the supporting feet's centroid (0.5 m).
void Renderer::draw_support_plane(const SceneState& s) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  Vec3 sum = Vec3::Zero();
  int n = 0;
  for (int i = 0; i < 6; ++i) {
    const leg_state_t& l = s.legs[size_t(i)];
    if (!s.have_leg[size_t(i)] || !std::isfinite(l.foot_earth[0]) || !std::isfinite(l.foot_earth[1])) continue;
    x0 = std::min(x0, l.foot_earth[0]), x1 = std::max(x1, l.foot_earth[0]);
    y0 = std::min(y0, l.foot_earth[1]), y1 = std::max(y1, l.foot_earth[1]);
    if (l.sub_phase == leg_state_t::SUB_SUPPORT) sum += Vec3(l.foot_earth[0], l.foot_earth[1], 0.0), ++n;
  }
  if (x0 > x1) return;
  x0 -= 0.3, x1 += 0.3, y0 -= 0.3, y1 += 0.3;
  const SupportPlane p = support_plane_of(s);
  const double X[4] = {x0, x1, x1, x0}, Y[4] = {y0, y0, y1, y1};
  glDisable(GL_LIGHTING);
  glEnable(GL_BLEND);
  glDepthMask(GL_FALSE);
  glDisable(GL_CULL_FACE);
  gl_rgb(kSupportPlane, 0.28f);
  glBegin(GL_QUADS);
  for (int k = 0; k < 4; ++k) glVertex3d(X[k], Y[k], plane_z(p, X[k], Y[k]) + 0.01);
  glEnd();
  glLineWidth(std::max(1.f, float(2.0 * layout_.scale)));
  gl_rgb(kSupportPlane);
  glBegin(GL_LINE_LOOP);
  for (int k = 0; k < 4; ++k) glVertex3d(X[k], Y[k], plane_z(p, X[k], Y[k]) + 0.01);
  glEnd();
  if (n > 0) {
    const Vec3 c(sum.x() / n, sum.y() / n, plane_z(p, sum.x() / n, sum.y() / n));
    const Vec3 tip = c + 0.5 * p.normal();
    glBegin(GL_LINES);
    glVertex3d(c.x(), c.y(), c.z());
    glVertex3d(tip.x(), tip.y(), tip.z());
    glEnd();
  }
  glEnable(GL_CULL_FACE);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
}

// Each leg's latest probe: a ring at the nominal point, a line to the chosen point and a disc there (found: a known
// flat point without an edge; else the point the search fell back to). Over everything (no depth test).
void Renderer::draw_probes(const SceneState& s) {
  glDisable(GL_LIGHTING);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glLineWidth(std::max(1.f, float(2.0 * layout_.scale)));
  for (int leg = 1; leg <= 6; ++leg) {
    const auto& pr = s.terrain->latest_probe(leg);
    if (!pr) continue;
    const foothold_probe_t& p = *pr;
    gl_rgb(kProbeNominal);
    glPushMatrix();
    glTranslated(p.nominal[0], p.nominal[1], p.nominal[2] + kMapLift);
    glScaled(0.18, 0.18, 1.0);
    glCallList(geo_.ring);
    glPopMatrix();
    glBegin(GL_LINES);
    glVertex3d(p.nominal[0], p.nominal[1], p.nominal[2] + kMapLift);
    glVertex3d(p.chosen[0], p.chosen[1], p.chosen[2] + kMapLift);
    glEnd();
    gl_rgb(p.found ? kProbeFound : kProbeNone);
    glPushMatrix();
    glTranslated(p.chosen[0], p.chosen[1], p.chosen[2] + kMapLift);
    glScaled(0.10, 0.10, 1.0);
    glCallList(geo_.unit_disc);
    glPopMatrix();
  }
  glEnable(GL_CULL_FACE);
  glEnable(GL_DEPTH_TEST);
}

}  // namespace asv::render
