// The supervisor on a terrain (docs/terrain.md "The controller on terrain").
#pragma once

#include "asv/scenario.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {

// With a scenario "terrain": WalkConfig::terrain on (the support plane fitted through the supporting feet, the
// working volumes shifted for the slope) and init.c's stance standing on the true ground under its footholds (the
// run's initial condition, like the initial pose). Without one: nothing changes.
void apply_scenario_terrain(const Scenario& sc, WalkConfig& walk);

}  // namespace asv
