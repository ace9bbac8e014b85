// The simulated machine (asv_vehicle): an observer of physical consistency (docs/vehicle.md).
// The thesis's model is kinematic: the body moves as the supervisor commands and every leg
// complies. VehicleModel holds the 18 actuators (d1, d2, theta of each leg) at the setpoints each
// leg commands; an actuator whose controller has gone silent holds its last position (hydraulic
// lock). Every tick it computes each foot's earth position from the body pose and the *measured*
// (held) joints, keeps sticky contacts and reports each supporting foot's slip from its touchdown
// point (along the ground: vertical motion inside the 1 mm contact band is not slip). Nothing
// flows back into control. Pure: no LCM, no I/O, no clocks. See docs/vehicle.md.
#pragma once

#include <memory>
#include <optional>

#include "asv/leg_kinematics.hpp"
#include "asv/terrain.hpp"
#include "asv/types.hpp"

namespace asv {

struct VehicleConfig {
  double ground_z = 0.0;            // level ground (support.c: z = 0) [m]
  double contact_tolerance = 1e-3;  // a foot with earth z <= ground_z + this is on the ground [m]
  // The true terrain (docs/terrain.md): when set, the ground under a foot is terrain->height(x, y) instead of
  // ground_z. nullptr (no scenario "terrain"): level ground_z, as before.
  std::shared_ptr<const Terrain> terrain;
};

// The vehicle after one tick.
struct VehicleSnapshot {
  PerLeg<JointValues> joints{};  // measured d1, d2 [m], theta [rad] (held when the controller is silent)
  PerLeg<bool> alive{};          // the leg's controller commanded this tick
  PerLeg<Vec3> foot_body{};      // FK(measured joints): the foot in the body frame [m]
  PerLeg<Vec3> foot_earth{};     // H(body pose) * foot_body [m]
  PerLeg<bool> contact{};        // the foot is on the ground
  PerLeg<Vec3> touchdown{};      // where a foot in contact touched down [m]; NaN when not in contact
  PerLeg<double> slip{};         // a foot in contact: its distance from the touchdown point along the
                                 // (level) ground, |(x, y) - touchdown (x, y)|; else 0 [m]
  double max_slip = 0.0;         // largest slip of this tick [m]
  PerLeg<double> ground{};       // the ground's height under each foot [m]
  PerLeg<double> clearance{};    // foot_earth z minus ground: > 0 above, < 0 below the ground [m]
};

class VehicleModel {
 public:
  explicit VehicleModel(VehicleConfig config = {});

  // Back to the stance of init.c (the joints of initial_foot_state), no contacts, no tick yet.
  void reset();

  // One tick. `commanded[i]` is leg i+1's setpoint of this tick (nullopt: its controller is silent,
  // the actuators hold). `reset`: contacts are re-established from scratch this tick (the
  // supervisor re-initialised; the feet and the body jumped back to the init pose). Non-finite
  // setpoints are treated as silence.
  VehicleSnapshot step(const Pose& body, const PerLeg<std::optional<JointValues>>& commanded, bool reset = false);

  const VehicleConfig& config() const { return config_; }
  const PerLeg<JointValues>& joints() const { return joints_; }
  const PerLeg<bool>& contact() const { return contact_; }
  const PerLeg<Vec3>& touchdown() const { return touchdown_; }
  int64_t steps() const { return steps_; }

 private:
  VehicleConfig config_;
  PerLeg<JointValues> joints_{};
  PerLeg<bool> contact_{};
  PerLeg<Vec3> touchdown_{};
  int64_t steps_ = 0;
};

// The joints of init.c's stance: the feet on its footholds (initial_foot_state) under the init pose.
JointValues initial_joints(int leg);

// A body pose that jumped back to the init pose (Pose{}) from farther than `min_jump` away in one
// tick: only a reset moves the body like that (the rate filters bound a tick's motion to a few cm).
// The fallback when LEG_COMMAND's reset flag was not seen.
bool looks_like_reset(const Pose& previous, const Pose& now, double min_jump = 0.1);

}  // namespace asv
