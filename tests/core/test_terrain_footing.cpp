// The controller on terrain (docs/terrain.md "The controller on terrain"): the support plane through the supporting
// feet, the working volumes on a slope, the foothold search on the map and the touchdown by contact.
#include <gtest/gtest.h>

#include <cmath>

#include "asv/body_motion.hpp"
#include "asv/foothold_selection.hpp"
#include "asv/support_plane.hpp"
#include "asv/terrain.hpp"
#include "asv/terrain_footing.hpp"

namespace asv {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// ---- the support plane

TEST(SupportPlaneFit, FourPointsWorkedCase) {
  // (0,0,0), (1,0,0), (0,1,0), (1,1,1): means (.5, .5, .25), Sxx = Syy = 1, Sxy = 0, Sxz = Syz = .5, so
  // z = .5 x + .5 y - .25
  const auto p = fit_support_plane({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 1)});
  ASSERT_TRUE(p);
  const double len = std::sqrt(1.5);
  EXPECT_NEAR(p->a, -0.5 / len, 1e-12);
  EXPECT_NEAR(p->b, -0.5 / len, 1e-12);
  EXPECT_NEAR(p->c, 1.0 / len, 1e-12);
  EXPECT_NEAR(p->height_of(Vec3(0.5, 0.5, 0.25)), 0.0, 1e-12);        // the centroid is on the plane
  EXPECT_NEAR(p->height_of(Vec3(0.0, 0.0, 1.0)), 1.25 / len, 1e-12);  // vertical 1.25 above, along the normal
}

TEST(SupportPlaneFit, ThroughThreeFeetExactlyAndRefusesCollinear) {
  // a tripod on z = 0.2 x - 0.1 y + 0.3
  auto z = [](double x, double y) { return 0.2 * x - 0.1 * y + 0.3; };
  const auto p = fit_support_plane({Vec3(1.8, 0.9, z(1.8, 0.9)), Vec3(0, -0.9, z(0, -0.9)), Vec3(-1.6, 1, z(-1.6, 1))});
  ASSERT_TRUE(p);
  const Vec3 n = Vec3(-0.2, 0.1, 1.0).normalized();
  EXPECT_NEAR((p->normal() - n).norm(), 0.0, 1e-12);
  EXPECT_NEAR(p->height_of(Vec3(0.4, 0.2, z(0.4, 0.2) + 1.0)), n.z(), 1e-12);
  EXPECT_FALSE(fit_support_plane({Vec3(0, 0, 0), Vec3(1, 1, 0), Vec3(2, 2, 1)}));  // collinear in x, y
  EXPECT_FALSE(fit_support_plane({Vec3(0, 0, 0), Vec3(1, 0, 0)}));
}

TEST(SupportPlaneFit, TheModelUsesTheSupportingFeetElseAllSix) {
  PerLeg<Vec3> feet;
  PerLeg<bool> sup{};
  for (int i = 0; i < kNumLegs; ++i) {
    const Vec3 f = initial_foot_state(i + 1).foothold;
    feet[i] = Vec3(f.x(), f.y(), std::tan(10 * kDeg) * f.x());  // a 10 deg slope up +x
  }
  feet[1].z() += 0.5;               // leg 2 (not supporting) in the air
  sup[0] = sup[3] = sup[4] = true;  // tripod 1, 4, 5
  const SupportPlane p = FittedSupportPlane().estimate(feet, sup);
  EXPECT_NEAR(std::acos(p.c), 10 * kDeg, 1e-12);
  EXPECT_NEAR(p.height_of(Vec3(0, 0, 0)), 0.0, 1e-12);
  sup.fill(false);  // nobody supporting: all six, leg 2 pulls the plane up
  const SupportPlane q = FittedSupportPlane().estimate(feet, sup);
  EXPECT_LT(q.height_of(Vec3(0, 0, 0)), -1e-3);
}

// ---- working volumes on a slope

TEST(SlopeVolumes, ShiftedDownhillByTheCentreOfGravitysProjection) {
  Pose level;
  EXPECT_EQ(slope_volume_shift(homogeneous_transform(level)), Vec3::Zero());
  Pose up;
  up.pitch = -10 * kDeg;  // the body parallel to a slope rising along +x (its x axis points up the slope)
  const Vec3 d = slope_volume_shift(homogeneous_transform(up));
  EXPECT_NEAR(d.x(), -1.6 * std::tan(10 * kDeg), 1e-12);  // 0.282 m downhill (body -x)
  EXPECT_NEAR(d.y(), 0.0, 1e-12);
  Pose across;
  across.roll = 10 * kDeg;  // parallel to a slope rising along +y (the body's y axis points up): downhill is -y
  EXPECT_NEAR(slope_volume_shift(homogeneous_transform(across)).y(), -1.6 * std::tan(10 * kDeg), 1e-12);
  Pose steep;
  steep.pitch = 14.9 * kDeg;
  EXPECT_NEAR(slope_volume_shift(homogeneous_transform(steep)).x(), kMaxVolumeShift, 1e-12);  // clamped
  const WorkingVolume v = shifted_volume(constrained_working_volume(1), d);
  EXPECT_NEAR(v.x.center, 1.55 + d.x(), 1e-12);
  EXPECT_NEAR(v.x.max - v.x.min, 1.2, 1e-12);
  EXPECT_NEAR(v.z.center, -1.6, 1e-12);
}

// ---- the foothold search

// A map whose known cells carry the terrain's height at their centres, over x0..x1, y0..y1.
ElevationMap map_of(const Terrain& t, double x0, double x1, double y0, double y1) {
  ElevationMap m;
  const int n = m.config().tile_cells;
  const double span = m.config().cell * n;
  for (int64_t tx = static_cast<int64_t>(std::floor(x0 / span)); tx * span < x1; ++tx)
    for (int64_t ty = static_cast<int64_t>(std::floor(y0 / span)); ty * span < y1; ++ty) {
      MapTile tile;
      tile.tx = tx, tile.ty = ty;
      tile.cells.assign(static_cast<std::size_t>(n * n), MapCell{});
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const double cx = tx * span + (i + 0.5) * m.config().cell, cy = ty * span + (j + 0.5) * m.config().cell;
          if (cx < x0 || cx > x1 || cy < y0 || cy > y1) continue;
          tile.cells[static_cast<std::size_t>(j * n + i)] = MapCell{t.height(cx, cy), 1e-4, 3};
        }
      m.put_tile(tile);
    }
  return m;
}

Terrain step_at_3(double h) {
  TerrainSpec s;
  s.kind = TerrainSpec::Kind::Steps;
  s.height = h, s.spacing = 2.0, s.start = 3.0, s.count = 1;
  return Terrain(s);
}

TEST(FootholdSearch, AvoidsAStepEdge) {
  const ElevationMap m = map_of(step_at_3(0.2), 0.0, 6.0, -2.0, 2.0);
  const FootholdSearchConfig c;
  // the nominal point 2 cm beyond the riser: its window spans both treads
  const FootholdQuality edge = foothold_quality(m, 3.02, 0.95, c);
  EXPECT_TRUE(edge.known);
  EXPECT_GT(edge.residual, c.max_residual);
  EXPECT_FALSE(edge.acceptable);
  const FootholdProbe p = search_foothold(m, Vec3(3.02, 0.95, 0.0), 0.0, c);
  ASSERT_TRUE(p.found);
  // the nearest cell whose 5 x 5 window stays on one tread: centre 3.25 (0.23 m away) rather than 2.75 (0.27 m)
  EXPECT_NEAR(p.chosen.x(), 3.25, 1e-9);
  EXPECT_NEAR(p.chosen.y(), 0.95, 1e-9);
  EXPECT_NEAR(p.chosen.z(), 0.2, 1e-9);
  EXPECT_NEAR(p.quality.residual, 0.0, 1e-9);
  EXPECT_GT(p.candidates, 1);
  // a nominal point well inside a tread is taken as it is, at the tread's height
  const FootholdProbe q = search_foothold(m, Vec3(3.61, -0.93, 0.0), 0.0, c);
  EXPECT_TRUE(q.found);
  EXPECT_EQ(q.candidates, 1);
  EXPECT_EQ(q.chosen.head<2>(), Vec3(3.61, -0.93, 0).head<2>());
  EXPECT_NEAR(q.chosen.z(), 0.2, 1e-9);
  // with the search radius below the distance to a good cell: not found, the nominal point at its cell's height
  FootholdSearchConfig small = c;
  small.radius = 0.15;
  const FootholdProbe r = search_foothold(m, Vec3(3.02, 0.95, 0.0), 0.0, small);
  EXPECT_FALSE(r.found);
  // none acceptable: the known point with the smallest residual within 0.15 m (every window there straddles the
  // riser: 0.08 m at best; the first of the ties, the nominal point, is kept)
  EXPECT_LE((r.chosen - r.nominal).head<2>().norm(), 0.15);
  EXPECT_NEAR(r.quality.residual, 0.08, 1e-9);
  // over the middle of a ditch 0.4 m wide: a window clear of both walls is 0.45 m away (cell centres 2.75 and 3.65),
  // beyond the 0.3 m radius; with 0.5 m the search reaches the near side
  TerrainSpec dspec;
  dspec.kind = TerrainSpec::Kind::Ditches;
  dspec.width = 0.4, dspec.depth = 0.3, dspec.spacing = 2.0, dspec.start = 3.0, dspec.count = 1;
  const ElevationMap dm = map_of(Terrain(dspec), 0.0, 6.0, -2.0, 2.0);
  EXPECT_FALSE(search_foothold(dm, Vec3(3.21, 0.0, 0.0), 0.0, c).found);
  FootholdSearchConfig wide = c;
  wide.radius = 0.5;
  const FootholdProbe d = search_foothold(dm, Vec3(3.21, 0.0, 0.0), 0.0, wide);
  ASSERT_TRUE(d.found);
  EXPECT_NEAR(d.chosen.x(), 3.65, 1e-9);  // 0.44 m against 0.46 m to 2.75
  EXPECT_NEAR(d.chosen.z(), 0.0, 1e-9);
  // the reach: cells beyond x = 3.2 not admissible, the other tread is taken
  const FootholdProbe s = search_foothold(m, Vec3(3.02, 0.95, 0.0), 0.0, c, [](const Vec3& v) { return v.x() < 3.2; });
  ASSERT_TRUE(s.found);
  EXPECT_NEAR(s.chosen.x(), 2.75, 1e-9);
  EXPECT_NEAR(s.chosen.z(), 0.0, 1e-9);
}

TEST(FootholdSearch, UnknownCellsAreNeverChosenAndSlopesAreFlatEnough) {
  TerrainSpec sl;
  sl.kind = TerrainSpec::Kind::Slope;
  sl.pitch = 10 * kDeg;
  const Terrain slope(sl);
  const ElevationMap m = map_of(slope, 2.0, 6.0, -2.0, 2.0);  // known from x = 2 m on
  const FootholdSearchConfig c;
  const FootholdQuality q = foothold_quality(m, 4.03, 0.51, c);
  EXPECT_TRUE(q.acceptable);
  EXPECT_NEAR(q.slope, 10 * kDeg, 1e-9);
  EXPECT_NEAR(q.residual, 0.0, 1e-9);
  EXPECT_NEAR(q.height, slope.height(4.03, 0.51), 1e-9);  // the fitted plane's height at the point itself
  // at x = 2.05 the window reaches unknown cells below x = 2: the search moves up the slope to x >= 2.25
  const FootholdProbe p = search_foothold(m, Vec3(2.05, 0.0, 0.0), -1.0, c);
  ASSERT_TRUE(p.found);
  EXPECT_NEAR(p.chosen.x(), 2.25, 1e-9);
  EXPECT_NEAR(p.chosen.z(), slope.height(2.25, p.chosen.y()), 1e-9);
  // nothing known near: not found, the fallback height
  const FootholdProbe u = search_foothold(m, Vec3(0.0, 0.0, 0.0), -1.0, c);
  EXPECT_FALSE(u.found);
  EXPECT_EQ(u.chosen, Vec3(0, 0, -1.0));
  // too steep: a 25 deg slope is refused
  TerrainSpec st = sl;
  st.pitch = 0.2617;  // the largest slope a scenario takes (15 deg) is accepted ...
  EXPECT_TRUE(foothold_quality(map_of(Terrain(st), 2, 6, -2, 2), 4.0, 0.0, c).acceptable);
  FootholdSearchConfig strict = c;
  strict.max_slope = 10 * kDeg;  // ... and refused above the stated limit
  EXPECT_FALSE(foothold_quality(map_of(Terrain(st), 2, 6, -2, 2), 4.0, 0.0, strict).acceptable);
}

// ---- the touchdown by contact

struct OneStep {
  FootState state;
  int touchdowns = 0, faults = 0, probes = 0;
  TerrainFootReport last_touchdown;
  int64_t ticks_below = 0;  // ticks with the foot more than 1 mm inside the ground
};

// Leg 1 of a standing body (no rates) through one wave cycle from the middle of its support: the true ground is
// `ground` under the foot, the map says `map_height` around it. The plant's rule (docs/vehicle.md): in contact at
// most 1 mm above the ground; clearance = foot z - ground.
OneStep walk_one_step(double ground, double map_height, bool with_map = true) {
  const double period = 2.0, dt = 0.01;
  TerrainSpec lv;
  const ElevationMap m = with_map ? map_of(Terrain(lv), 0.5, 3.5, -0.5, 2.5) : ElevationMap();
  ElevationMap shifted;  // the map's heights raised to map_height
  for (const auto& [k, t] : m.tiles()) {
    MapTile c = t;
    for (MapCell& cell : c.cells) cell.height += map_height;
    shifted.put_tile(c);
  }
  OneStep out;
  FootState s = initial_foot_state(1);
  FootTickInput in;
  in.h = homogeneous_transform(Pose{});
  in.invh = inverse_transform(in.h);
  in.period = period;
  in.cwv = constrained_working_volume(1);
  in.dt = dt;
  bool contact = true;
  double clearance = 0.0;
  for (int k = 0; k <= 200; ++k) {
    in.phase = std::fmod(0.25 + k * dt / period, 1.0);
    TerrainFootInput tf;
    tf.map = &shifted;
    tf.contact = contact, tf.clearance = clearance;
    TerrainFootReport rep;
    s = terrain_foot_trajectory(1, s, in, tf, &rep);
    out.probes += rep.probe.has_value();
    if (rep.touched_down) ++out.touchdowns, out.last_touchdown = rep;
    out.faults += rep.fault;
    // the ground under the foot: `ground` behind x = 1.7 m (where it steps to, the volume centre 1.55 m; init.c's
    // foothold at 1.81 m stays on z = 0), the plant's rule
    const double g = s.foot_earth.x() < 1.7 ? ground : 0.0;
    clearance = s.foot_earth.z() - g;
    contact = clearance <= 1e-3;
    out.ticks_below += clearance < -1e-3;
  }
  out.state = s;
  return out;
}

TEST(TouchdownByContact, OnAStepHigherThanExpectedTheFootStopsEarly) {
  // the map says 0, the ground is 0.1 m higher: the foot meets it on the way down and stops on it
  const OneStep r = walk_one_step(0.1, 0.0);
  EXPECT_EQ(r.probes, 1);
  EXPECT_EQ(r.touchdowns, 1);
  EXPECT_EQ(r.faults, 0);
  EXPECT_EQ(r.state.sub, SubPhase::Support);
  EXPECT_NEAR(r.state.foot_earth.z(), 0.1, 1e-12);  // on the ground, not inside it
  EXPECT_NEAR(r.state.foothold.z(), 0.1, 1e-12);    // fh takes the height it found
  EXPECT_NEAR(r.last_touchdown.expected_z, 0.0, 1e-12);
  EXPECT_LE(r.ticks_below, 1);  // inside the ground for at most the tick the contact was found in
}

TEST(TouchdownByContact, OnAStepLowerThanExpectedTheFootGoesOnDown) {
  // the map says 0, the ground is 0.15 m lower: the foot pauses at 0, finds nothing and goes on down to it
  const OneStep r = walk_one_step(-0.15, 0.0);
  EXPECT_EQ(r.touchdowns, 1);
  EXPECT_EQ(r.faults, 0);
  EXPECT_NEAR(r.state.foot_earth.z(), -0.15, 1e-12);
  EXPECT_NEAR(r.last_touchdown.foot.z() - r.last_touchdown.expected_z, -0.15, 1e-12);
  // and as expected: down by contact at the map's height, never inside the ground
  const OneStep e = walk_one_step(0.05, 0.05);
  EXPECT_EQ(e.touchdowns, 1);
  EXPECT_NEAR(e.state.foot_earth.z(), 0.05, 1e-12);
  EXPECT_EQ(e.ticks_below, 0);
}

TEST(TouchdownByContact, NoGroundWithinTheSearchDepthIsAFault) {
  const OneStep r = walk_one_step(-(kTouchdownSearchDepth + 0.1), 0.0);
  EXPECT_EQ(r.touchdowns, 0);
  EXPECT_EQ(r.faults, 1);
  EXPECT_NEAR(r.state.foot_earth.z(), -kTouchdownSearchDepth, 1e-12);  // it stopped at the search depth
}

TEST(TouchdownByContact, WithoutAMapTheExpectedHeightIsTheBodysGroundPlane) {
  const OneStep r = walk_one_step(0.08, 0.0, false);
  EXPECT_EQ(r.probes, 1);
  EXPECT_EQ(r.touchdowns, 1);
  EXPECT_NEAR(r.last_touchdown.expected_z, 0.0, 1e-12);  // the volume centre 1.6 m below the level body at H0
  EXPECT_NEAR(r.state.foot_earth.z(), 0.08, 1e-12);
}

TEST(TouchdownByContact, WhereTheMapIsUnknownTheFootLooksTwiceAsDeep) {
  // no map: the expected height is the body's ground plane (0), a guess; the placement goes on down to
  // kUnknownTouchdownSearchDepth below it (the wave gait's first steps onto a lower tread, unseen by the rangefinder)
  const OneStep r = walk_one_step(-0.3, 0.0, false);
  EXPECT_EQ(r.touchdowns, 1);
  EXPECT_EQ(r.faults, 0);
  EXPECT_NEAR(r.state.foot_earth.z(), -0.3, 1e-12);
  EXPECT_LE(r.ticks_below, 1);
  // deeper than that: a touchdown fault at the unknown search depth
  const OneStep f = walk_one_step(-(kUnknownTouchdownSearchDepth + 0.1), 0.0, false);
  EXPECT_EQ(f.touchdowns, 0);
  EXPECT_EQ(f.faults, 1);
  EXPECT_NEAR(f.state.foot_earth.z(), -kUnknownTouchdownSearchDepth, 1e-12);
  // with the map known around the foothold the search depth stays kTouchdownSearchDepth (the test above)
  EXPECT_LT(kTouchdownSearchDepth, kUnknownTouchdownSearchDepth);
}

// Leg 1 of a body walking at `rates` on level, known ground, from the middle of its support to its first transfer
// tick: the probe of its wave touchdown.
FootholdProbe first_wave_probe(const BodyRates& rates) {
  TerrainSpec lv;
  const ElevationMap m = map_of(Terrain(lv), -1.0, 5.0, -2.0, 3.0);
  FootState s = initial_foot_state(1);
  FootTickInput in;
  in.h = homogeneous_transform(Pose{});
  in.invh = inverse_transform(in.h);
  in.period = 2.0;
  in.cwv = constrained_working_volume(1);
  in.rates = rates;
  for (int k = 0; k <= 200; ++k) {
    in.phase = std::fmod(0.25 + k * in.dt / in.period, 1.0);
    TerrainFootInput tf;
    tf.map = &m;
    tf.contact = s.sub == SubPhase::Support;
    TerrainFootReport rep;
    s = terrain_foot_trajectory(1, s, in, tf, &rep);
    if (rep.probe) return *rep.probe;
  }
  ADD_FAILURE() << "no probe in 200 ticks";
  return {};
}

TEST(WaveTouchdown, FromTheMotionOverTheGroundNotTheRegulatedRates) {
  BodyRates walk;
  walk.trans = Vec3(0.5, 0.0, 0.0);
  const FootholdProbe plain = first_wave_probe(walk);
  // the attitude and altitude regulation settling onto a new support plane (a pitch rate of 0.3 rad/s and a vertical
  // rate): the listing's rule would take the nearest face along the centre point's velocity, now nearly vertical
  BodyRates settling = walk;
  settling.rot = Vec3(0.0, 0.3, 0.0);
  settling.trans.z() = 0.05;
  const WorkingVolume v = constrained_working_volume(1);
  EXPECT_LT(wave_touchdown_body(v, settling).x() - v.x.center, 0.05);  // the stroke it would leave: almost none
  EXPECT_GT(wave_touchdown_body(v, walk).x() - v.x.center, 0.3);
  const FootholdProbe regulated = first_wave_probe(settling);
  // the terrain trajectory's touchdown is the same: forward in the volume by the walk's share of the stroke
  EXPECT_NEAR(regulated.nominal.x(), plain.nominal.x(), 1e-12);
  EXPECT_NEAR(regulated.nominal.y(), plain.nominal.y(), 1e-12);
  EXPECT_GT(plain.nominal.x(), v.x.center + 0.3);
  EXPECT_TRUE(plain.found);
}

}  // namespace
}  // namespace asv
