#include "asv/supervisor_terrain.hpp"

#include "asv/terrain.hpp"

namespace asv {

void apply_scenario_terrain(const Scenario& sc, WalkConfig& walk) {
  if (!sc.terrain) return;
  walk.terrain = true;
  const Terrain ground(sc.terrain->spec);
  for (int leg = 1; leg <= kNumLegs; ++leg) {
    const Vec3 f = initial_foot_state(leg).foothold;
    walk.stance_ground[leg - 1] = ground.height(f.x(), f.y());
  }
}

}  // namespace asv
