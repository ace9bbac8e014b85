// The feet on a terrain (docs/terrain.md "The controller on terrain"): the working volumes shifted for the slope,
// the foothold search on the elevation map (a probe) and the touchdown by contact. Pure: the map and the plant's
// contact come in as values; the leg controller (walk_cycle.hpp LegController) and the supervisor call these only
// when the scenario has a terrain. Without one the listing's level-ground trajectory (foot_trajectory.cpp) runs
// unchanged.
#pragma once

#include <functional>
#include <optional>

#include "asv/elevation_map.hpp"
#include "asv/foot_trajectory.hpp"
#include "asv/types.hpp"
#include "asv/working_volume.hpp"

namespace asv {

// ---- working volumes on a slope
// The body is kept parallel to the support plane, so the volumes (body frame) stay where they were relative to the
// ground; what the slope moves is the centre of gravity's vertical projection, which falls downhill of the body
// origin's normal projection by |z_c|·tan(slope). Each volume is shifted in body x, y by that offset, so that the
// footprint stays centred under the centre of gravity (the adjustment the thesis leaves to Lee's working-volume
// changes): shift = z_c · g.xy / g.z, with g = R^T (0, 0, -1) gravity's direction in the body frame and z_c the
// volume's centre height (-1.60 m), each component clamped to +-kMaxVolumeShift. Level body: no shift.
constexpr double kMaxVolumeShift = 0.3;  // [m]
Vec3 slope_volume_shift(const Mat4& h, double center_z = thesis::kCwvZCenter);
WorkingVolume shifted_volume(const WorkingVolume& v, const Vec3& shift);
PerLeg<WorkingVolume> slope_volumes(const PerLeg<WorkingVolume>& v, const Mat4& h);

// ---- the foothold search (one call = one probe)
struct FootholdSearchConfig {
  double radius = 0.3;         // candidates: cells whose centre is within this of the nominal point (x, y) [m]
  int window = 2;              // the quality window: (2·window + 1)^2 cells centred on the candidate (0.5 m square)
  double max_residual = 0.03;  // flat enough: every window cell within this of the window's fitted plane [m]
  double max_slope = 0.35;     // and that plane's slope at most this [rad] (20 deg)
};

// The quality of the ground around earth (x, y) on the map: the window's cells (all must be known) fitted by a
// least-squares plane (z = h(x, y)); the residual is the largest |cell height - plane| (a riser or a ditch wall in
// the window leaves residuals of a sizeable share of its height: an edge), the slope that of the plane.
struct FootholdQuality {
  bool known = false;       // every window cell known
  int cells = 0;            // window cells known
  double residual = 0.0;    // [m]
  double slope = 0.0;       // [rad]
  double height = 0.0;      // the fitted plane's height at (x, y) [m]
  bool acceptable = false;  // known, residual <= max_residual, slope <= max_slope
};
FootholdQuality foothold_quality(const ElevationMap& map, double x, double y, const FootholdSearchConfig& c);

struct FootholdProbe {
  bool found = false;           // an acceptable point within the radius
  Vec3 nominal = Vec3::Zero();  // the gait's point (z: the map's height there, or the fallback)
  Vec3 chosen = Vec3::Zero();   // the foothold taken (the nominal point when none was found)
  int candidates = 0;           // points whose quality was evaluated
  FootholdQuality quality;      // of the chosen point
};
// The search: the nominal point itself first; then the cells within the radius, nearest first (ties in cell order),
// that `admissible` accepts at their fitted height (the leg's reach; empty: all); the first acceptable one is taken
// (its centre, at the
// fitted height). None acceptable (not found): of the points with a fully known window the one with the smallest
// residual, at its fitted height; none known: the nominal point, at the map's height of its cell, else at
// `fallback_z`.
FootholdProbe search_foothold(const ElevationMap& map, const Vec3& nominal, double fallback_z,
                              const FootholdSearchConfig& c, const std::function<bool(const Vec3&)>& admissible = {});

// The FTL front legs search at most this far across their track (the body's y axis) [m].
constexpr double kFtlLateralSearch = 0.1;

// ---- the touchdown by contact
// How far below the expected ground the placement goes on looking for the ground [m] (then: a touchdown fault).
constexpr double kTouchdownSearchDepth = 0.2;
// The same where the foothold's quality window is not fully known on the map when the placement begins (its expected
// height is then the support plane extended, which on steps can be off by a riser's height): twice as deep [m].
constexpr double kUnknownTouchdownSearchDepth = 0.4;

// A leg's terrain inputs for one tick (LegTickCommand::terrain).
struct TerrainFootInput {
  const ElevationMap* map = nullptr;  // the controller's map (the leg's copy of TERRAIN_TILE); nullptr: none known
  bool contact = false;               // GROUND_CONTACT of the previous tick: this foot was on the ground
  double clearance = 0.0;             // and its height above the ground then [m] (< 0: below)
  FootholdSearchConfig search;
  double search_depth = kTouchdownSearchDepth;
  double unknown_search_depth = kUnknownTouchdownSearchDepth;  // the foothold's window not fully known on the map
};

// What the terrain trajectory did this tick.
struct TerrainFootReport {
  std::optional<FootholdProbe> probe;  // a foothold search (a probe)
  bool touched_down = false;           // the foot came down on the ground by contact this tick
  bool fault = false;                  // the placement ended at the search depth without contact
  double expected_z = 0.0;             // with either: the height the foot was expected at [m]
  Vec3 foot = Vec3::Zero();            // with either: where the foot is [m]
};

// foot_trajectory() on a terrain:
//  - lift-off as the listing (FOOTLIFTHEIGHT up);
//  - transfer: the foothold fh is chosen at the first transfer tick and kept (the wave gait's touchdown point, at
//    the volume's centre height, is predicted where the body will be at the end of the transfer, at the current
//    rates, and searched among the
//    points inside the volume at that pose; it is searched again when a new prediction puts fh outside the volume;
//    the FTL front legs
//    search around the listing's point moved by the volumes' slope shift, at most kFtlLateralSearch across the
//    track; the followers take fh = oldfh of the leg ahead as it stood); x, y approach
//    fh as the listing, z approaches max(z, fh z + FOOTLIFTHEIGHT) (a step up is cleared);
//  - placement: from the transfer height down toward fh z - search_depth (unknown_search_depth when fh's quality
//    window is not fully known on the map at the placement's first tick), pausing one tick at the expected height
//    fh z; the plant's contact (of the previous tick) stops the foot where the ground is (z - clearance) and fh
//    takes that height; at the end of the placement without contact: a touchdown fault (the foot stays);
//  - support: the foot stays.
// The expected height of fh comes from the map (search_foothold); where the map is unknown, the nominal point's own
// height through H: on the body's ground plane, i.e. the support plane extended (the body is regulated parallel to
// it at H0).
FootState terrain_foot_trajectory(int leg, const FootState& previous, const FootTickInput& in,
                                  const TerrainFootInput& terrain, TerrainFootReport* report = nullptr);

// hold_trajectory() on a terrain: a foot in the air goes down until the plant reports contact (then it stands on
// the ground there), at most to fh z - search_depth.
FootState terrain_hold_trajectory(const FootState& previous, const FootTickInput& in, double speed,
                                  const TerrainFootInput& terrain);

}  // namespace asv
