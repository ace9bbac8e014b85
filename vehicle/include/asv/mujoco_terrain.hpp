// The true terrain in the physical plant (docs/terrain.md "The true terrain in the plant"): the plant's model file
// compiled with its ground plane ("ground") replaced by a MuJoCo height field sampled from the same Terrain.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "asv/terrain.hpp"

struct mjModel_;

namespace asv {

// The window of the terrain the height field covers and its sample spacing [m].
struct MujocoTerrainWindow {
  double x_min = -20.0, x_max = 80.0, y_min = -50.0, y_max = 50.0;
  double resolution = 0.1;
};

// Parses the MJCF file, turns its geom "ground" into a height field of the terrain over the window (sampled at the
// grid points, bilinear in between as MuJoCo renders and collides it; a riser or a wall becomes a ramp one sample
// wide) as far below the terrain as the plane lay below z = 0 (a foot radius), and compiles the model. nullptr
// with the reason in `error` when it cannot.
mjModel_* load_model_on_terrain(const std::string& path, const Terrain& terrain, const MujocoTerrainWindow& window,
                                std::string* error);

// The top of the model's height field "ground" under each earth (x, y), by a ray straight down (mj_rayHfield): z [m],
// NaN where the ray misses it. For checks: the model as the plant simulates it.
std::vector<double> model_ground_heights(const mjModel_* m, const std::vector<std::pair<double, double>>& xy);
// Frees a model of load_model_on_terrain.
void free_model(mjModel_* m);

}  // namespace asv
