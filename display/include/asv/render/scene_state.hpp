// What one frame shows (the newest state of every message the display listens to), the assembly of
// complete ticks from BODY_STATE and LEG_STATE_1..6, and the frame schedule: frame i (1, 2, ...)
// shows the tick nearest to the simulation time i/fps.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>

#include "asv/body_state_t.hpp"
#include "asv/driver_command_t.hpp"
#include "asv/dynamics_t.hpp"
#include "asv/event_t.hpp"
#include "asv/leg_state_t.hpp"
#include "asv/plant_state_t.hpp"
#include "asv/tick_assembler.hpp"

namespace asv::render {

class TerrainScene;  // terrain_scene.hpp

struct SceneState {
  body_state_t body{};
  std::array<leg_state_t, 6> legs{};
  std::array<bool, 6> have_leg{};
  std::optional<driver_command_t> driver;  // newest DRIVER_COMMAND seen (live operator input)
  std::deque<event_t> events;              // recent events of severity >= WARNING, oldest first
  bool have_body = false;
  // The physical plant's state of this tick (PLANT_STATE, asv_sim --plant mujoco; docs/dynamics.md): when present
  // the vehicle is drawn at its true pose and the supervisor's pose as a ghost (docs/display.md).
  std::optional<plant_state_t> plant;
  // The controller's dynamics estimate of this tick (DYNAMICS, --dynamics; docs/dynamics.md): with --forces the ZMP
  // beside the CG's projection, the supporting feet's ground forces as arrows and the actuator-load panel.
  std::optional<dynamics_t> dynamics;
  // The ground as the display knows it (docs/display.md "Terrain"): the true terrain, the map, the probes, the scan.
  // nullptr (or a scene without a true terrain and without map or probes): the level board as before.
  const TerrainScene* terrain = nullptr;
};

// The scene as the physical plant has it: the body at PLANT_STATE's true pose, each leg at its measured joints
// (foot, knee and linkage from the core's kinematics), the feet at PLANT_STATE's foot points, a foot in contact
// drawn as supporting, else in the air. `s` without a plant state is returned as it is.
SceneState true_pose_scene(const SceneState& s);

// Frames of a run of duration D: round(D * fps); the tick of frame i: the nearest to i/fps.
int64_t frame_count(double duration_s, double fps);
int64_t frame_tick(int64_t frame, double fps, double dt);
// The last frame whose tick is <= `tick` (0 if none).
int64_t last_frame_at_or_before(int64_t tick, double fps, double dt);

// Collects messages; calls on_tick(state) once per tick k, when BODY_STATE k and the six
// LEG_STATE_n of k are in, or at BODY_STATE k when the tick went on without some leg (faulty, or
// its state missed): that leg keeps the state drawn last. With `newest_legs` (realtime, where a leg
// may be late) every BODY_STATE k is drawn at once, a leg whose state for k is not in with its
// newest state. The ticks are assembled by asv::TickAssembler (asv/tick_assembler.hpp).
class SceneAssembler {
 public:
  using Callback = std::function<void(const SceneState&)>;
  explicit SceneAssembler(Callback on_tick, bool newest_legs = false, std::size_t max_events = 6);
  void body(const body_state_t& b);
  void leg(const leg_state_t& l, bool valid = true);  // valid: TickAssembler::part
  void event(const event_t& e);
  void driver(const driver_command_t& d);
  int64_t last_tick() const { return ticks_.last_tick(); }
  const SceneState& state() const { return state_; }

 private:
  using Ticks = asv::TickAssembler<body_state_t, leg_state_t, 6>;
  void on_tick(const Ticks::Tick& t);
  Callback cb_;
  bool newest_legs_;
  std::size_t max_events_;
  SceneState state_;
  Ticks ticks_;
};

}  // namespace asv::render
