// The 2D overlay: header (simulation time, gait, mode), the status report (status.c), the control
// panel (driver.c: ordered vs actual rate bars in wave gait, the steering-point joystick in FTL),
// the warning boxes (con_work_vol.c "OUTSIDE CWV", decelerate.c "DECELERATION"), recent events; with a dynamics
// estimate the actuator-load panel.
#pragma once

#include <memory>

#include "asv/render/renderer.hpp"

namespace asv::render {

class Panels {
 public:
  Panels(const Layout& l, int w, int h);
  void draw(const SceneState& s) const;

 private:
  void header(const SceneState& s) const;
  void status(const SceneState& s) const;
  void control(const SceneState& s) const;
  void warnings(const SceneState& s) const;
  void legend() const;
  void events(const SceneState& s) const;
  void loads(const SceneState& s) const;  // the actuator-load panel (DYNAMICS)
  Layout l_;
  int w_, h_;
  std::unique_ptr<Font> mono_, bold_, big_, small_;
};

}  // namespace asv::render
