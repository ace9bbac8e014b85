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
constexpr double kFootPadRadius = 0.14;    // foot pad: a disc standing on the foot point [m]
constexpr double kFootPadHeight = 0.07;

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
};

}  // namespace asv::render
