// The display's renderer: one OSMesa context (off-screen, RGBA, 24-bit depth, 8-bit stencil), the
// static geometry compiled once, and per frame only transforms: sky, checkerboard ground, overlays,
// shadows, the vehicle (body, cab, eye, six pantograph legs placed from LEG_STATE's joints so that
// each foot sits at its foot position), foot pads coloured by support / air, then the 2D panels.
#pragma once

#include <GL/osmesa.h>

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "asv/render/camera.hpp"
#include "asv/render/geometry.hpp"
#include "asv/render/scene_state.hpp"
#include "asv/render/terrain_scene.hpp"
#include "asv/render/text.hpp"

namespace asv::render {

// Colours that tests look for (8-bit sRGB, drawn unlit so they appear exactly).
struct Rgb8 {
  uint8_t r, g, b;
};
constexpr Rgb8 kFootSupport{200, 20, 40};  // supporting foot pad
constexpr Rgb8 kFootAir{40, 120, 255};     // foot in lift-off, transfer or placement
constexpr Rgb8 kLinkageOpen{255, 0, 255};  // straight shank where the linkage cannot close
constexpr Rgb8 kGhost{20, 20, 20};         // the supervisor's pose drawn as an outline beside the true pose
constexpr Rgb8 kGroundA{60, 150, 60};      // checkerboard green
constexpr Rgb8 kGroundB{235, 238, 230};    // checkerboard white
constexpr Rgb8 kWarnCwv{220, 20, 20};      // "OUTSIDE CWV" box
constexpr Rgb8 kWarnDecel{250, 215, 0};    // "DECELERATION" box
constexpr Rgb8 kZmp{230, 0, 200};          // the ZMP's disc (a feasible force distribution)
constexpr Rgb8 kForce{255, 140, 0};        // a supporting foot's ground force arrow
// the terrain (docs/display.md "Terrain"): overlays drawn unlit, so they appear exactly
constexpr Rgb8 kMapUnknown{92, 92, 100};    // a cell of a held map tile without a hit (unknown)
constexpr Rgb8 kScan{230, 30, 30};          // the rangefinder's hit points of the latest scan
constexpr Rgb8 kProbeFound{0, 220, 220};    // a probe's chosen point: a known, flat point without an edge
constexpr Rgb8 kProbeNone{255, 120, 200};   // a probe that found none acceptable: the point it fell back to
constexpr Rgb8 kProbeNominal{20, 20, 160};  // the gait's nominal point of the probe (a ring)
constexpr Rgb8 kSupportPlane{70, 40, 200};  // the support plane's outline (its patch is translucent)
// The map's palette for u in [0, 1] (blue, cyan, green, yellow, red): height from the map's lowest to its highest
// known cell, or sigma from 0 to kMapSigmaFull.
Rgb8 map_palette(double u);
constexpr double kMapSigmaFull = 0.02;   // [m]: the red end of the sigma scale
constexpr double kFootPadRadius = 0.14;  // foot pad: a disc standing on the foot point [m]
constexpr double kFootPadHeight = 0.07;

enum class MapMode { Off, Height, Sigma };

struct RenderOptions {
  int width = 1280, height = 720;
  ViewMode view = ViewMode::Chase;
  FreeCamera free;
  bool footholds = false, support = false, volumes = false;
  bool panels = true, shadows = true;
  // with a plant state (SceneState::plant): the vehicle at the true pose, the supervisor's as a ghost (outline)
  bool true_pose = true;
  // with a dynamics estimate (SceneState::dynamics): the ZMP, the feet's force arrows, the actuator-load panel
  bool forces = false;
  // with a terrain scene (SceneState::terrain; docs/display.md "Terrain"): the elevation map coloured by height or
  // sigma, the latest scan's hit points, the support plane through the supporting feet, each leg's latest probe
  MapMode map = MapMode::Off;
  bool scan = false, support_plane = false, probes = false;
};

struct Rect {
  int x = 0, y = 0, w = 0, h = 0;  // pixels, top-left origin
};

// Where the panels are (pixels, top-left origin); tests read the warning boxes.
struct Layout {
  double scale = 1.0;
  Rect header, status, control, warn_cwv, warn_decel, events, legend;
  Rect loads;  // the actuator-load panel (with a dynamics estimate)
};
Layout make_layout(int w, int h);

class Panels;

class Renderer {
 public:
  explicit Renderer(const RenderOptions& o);  // throws std::runtime_error (OSMesa, fonts)
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders the state; returns the image, top-down RGBA, width*height*4 bytes.
  const uint8_t* render(const SceneState& s);
  Camera camera(const SceneState& s) const;
  const Layout& layout() const { return layout_; }
  const RenderOptions& options() const { return opt_; }
  int width() const { return opt_.width; }
  int height() const { return opt_.height; }

 private:
  void draw_sky(const Camera& cam);
  void draw_ground(const Vec3& centre);
  void draw_vehicle(const SceneState& s, bool shadow);
  void draw_ghost(const SceneState& s);
  void draw_feet(const SceneState& s);
  void draw_footholds(const SceneState& s);
  void draw_support(const SceneState& s);
  void draw_volumes(const SceneState& s);
  void draw_forces(const SceneState& s);  // the ZMP and the feet's ground forces (DYNAMICS)
  void update_foothold_marks(const SceneState& s);
  // the terrain (terrain_draw.cpp)
  void draw_terrain(const Camera& cam, const Terrain& t);  // the true terrain: a lit heightfield, textured as the board
  void draw_map(const SceneState& s);
  void draw_scan(const SceneState& s);
  void draw_support_plane(const SceneState& s);
  void draw_probes(const SceneState& s);
  // the height at which a ground overlay is drawn at (x, y): `level` without a true terrain (as before), else the
  // support plane's (or with `on_ground` the true ground's) plus `lift`
  double overlay_z(const SceneState& s, double x, double y, double level, double lift, bool on_ground) const;

  RenderOptions opt_;
  Layout layout_;
  OSMesaContext ctx_ = nullptr;
  std::vector<uint8_t> gl_buf_, out_;
  VehicleGeometry geo_;
  Ground ground_;
  std::unique_ptr<Panels> panels_;
  struct Mark {
    double x, y;
    int legs;  // bit (leg-1) of every leg that stood on it
  };
  std::deque<Mark> marks_;
  struct TerrainCache;  // the heightfield's chunks and the map's tiles compiled into display lists
  std::unique_ptr<TerrainCache> tcache_;
};

}  // namespace asv::render
