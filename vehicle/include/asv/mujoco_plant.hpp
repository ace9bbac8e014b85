// The physical plant (asv_vehicle --plant mujoco, docs/dynamics.md): the ASV's model file (models/asv.xml, written
// by models/generate.py) simulated in MuJoCo. The body is free; each leg's d1, d2, theta are position servos that
// follow the legs' setpoints (ramped over the tick, with the ramp's velocity as feed-forward); the feet are spheres
// with Coulomb friction on a level ground. Several physics steps per tick, deterministic. It reports the true body
// pose and rates, the measured joints and actuator forces, each foot's ground force, contact and slip, and tipping.
// An observer only: nothing it computes goes back into control.
#pragma once

#include <array>
#include <memory>
#include <string>

#include "asv/leg_kinematics.hpp"
#include "asv/plant_state_t.hpp"
#include "asv/terrain.hpp"
#include "asv/types.hpp"

namespace asv {

// The model file shipped with the sources (models/asv.xml); asv_vehicle --plant-model overrides it.
std::string default_plant_model();

struct MujocoPlantConfig {
  std::string model_path = default_plant_model();
  double dt = 0.01;                 // the tick [s]: ceil(dt / the model's timestep) physics steps per tick
  double settle = 0.5;              // at a reset: physics time holding the stance before the first tick [s]
  double contact_threshold = 10.0;  // a foot is in contact above this normal force [N]
  double tip_limit = 0.0872664626;  // tipped: the body's z axis more than 5 deg from the commanded one's [rad]
  // The true terrain (docs/terrain.md): the model's ground becomes its height field (mujoco_terrain.hpp); nullptr:
  // the model's level ground plane.
  std::shared_ptr<const Terrain> terrain;
};

class MujocoPlant {
 public:
  // Loads and compiles the model; throws std::runtime_error naming the file and MuJoCo's message.
  explicit MujocoPlant(MujocoPlantConfig config = {});
  ~MujocoPlant();
  MujocoPlant(const MujocoPlant&) = delete;
  MujocoPlant& operator=(const MujocoPlant&) = delete;

  // The body at `pose` with the joints `q`, at rest; then `settle` seconds of physics holding them.
  void reset(const Pose& pose, const PerLeg<JointValues>& q);
  // One tick: the servos move from the last setpoints to `q` over dt (a reset first if there was none).
  // `commanded`: the supervisor's pose of this tick (for position_error, attitude_error and yaw unwrapping).
  plant_state_t step(const Pose& commanded, const PerLeg<JointValues>& q, int64_t tick, double t, int64_t utime);

  int substeps() const { return substeps_; }
  double timestep() const;
  double total_mass() const;
  double max_slip() const { return max_slip_; }               // largest slip of a foot in contact so far [m]
  double max_position_error() const { return max_pos_err_; }  // [m], over the ticks so far
  double max_attitude_error() const { return max_att_err_; }  // [rad]
  bool ever_tipped() const { return ever_tipped_; }
  // The ground's vertical force on the six feet (a tick's mean) as a share of the weight, the least and the largest
  // over the ticks so far (1 when nothing accelerates; a hop at lift-off shows as a low and a high; docs/dynamics.md)
  double min_load_share() const { return min_load_; }
  double max_load_share() const { return max_load_; }
  int64_t ticks() const { return ticks_; }
  double step_seconds() const { return step_seconds_; }  // CPU time spent in step() [s] (a benchmark, not a state)
  const MujocoPlantConfig& config() const { return config_; }

 private:
  struct Impl;
  MujocoPlantConfig config_;
  std::unique_ptr<Impl> impl_;
  int substeps_ = 1;
  bool placed_ = false;
  PerLeg<JointValues> last_q_{};
  PerLeg<bool> contact_{};
  PerLeg<Vec3> touchdown_{};
  double max_slip_ = 0.0, max_pos_err_ = 0.0, max_att_err_ = 0.0;
  double min_load_ = 0.0, max_load_ = 0.0;
  double weight_ = 0.0;  // the model's total mass times |g| [N]
  bool ever_tipped_ = false;
  int64_t ticks_ = 0;
  double step_seconds_ = 0.0;
};

}  // namespace asv
