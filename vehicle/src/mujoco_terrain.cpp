#include "asv/mujoco_terrain.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace asv {

// On a height field the feet are spheres of 1 cm: MuJoCo collides a sphere with the field's prisms, and the level
// plane's 1 mm sphere (models/generate.py FOOT_RADIUS) catches on their edges at 0.1 m cells (measured on the shipped
// terrain scenarios: ground forces below zero and a slope walk 0.49 m off its pose). The rolling that the small sphere
// avoids on the plane (docs/dynamics.md "The foot contact") stays on terrain: about 3 mm a stance.
constexpr double kHeightFieldFootRadius = 0.01;  // [m]

mjModel* load_model_on_terrain(const std::string& path, const Terrain& terrain, const MujocoTerrainWindow& w,
                               std::string* error) {
  char err[1000] = "";
  mjSpec* spec = mj_parseXML(path.c_str(), nullptr, err, sizeof err);
  if (!spec) {
    if (error) *error = err;
    return nullptr;
  }
  mjsElement* el = mjs_findElement(spec, mjOBJ_GEOM, "ground");
  mjsGeom* ground = el ? mjs_asGeom(el) : nullptr;
  if (!ground) {
    if (error) *error = "the model has no geom \"ground\" (write it with models/generate.py)";
    mj_deleteSpec(spec);
    return nullptr;
  }
  // samples: column c along x, row r along y (row 0 at y_min), MuJoCo's layout of a height field
  const int ncol = static_cast<int>(std::lround((w.x_max - w.x_min) / w.resolution)) + 1;
  const int nrow = static_cast<int>(std::lround((w.y_max - w.y_min) / w.resolution)) + 1;
  std::vector<float> h(static_cast<std::size_t>(nrow) * ncol);
  for (int r = 0; r < nrow; ++r)
    for (int c = 0; c < ncol; ++c)
      h[static_cast<std::size_t>(r) * ncol + c] =
          static_cast<float>(terrain.height(w.x_min + c * w.resolution, w.y_min + r * w.resolution));
  const auto mm = std::minmax_element(h.begin(), h.end());
  const double lo = *mm.first, range = std::max(1e-6, static_cast<double>(*mm.second) - lo);
  for (float& v : h) v = static_cast<float>((v - lo) / range);  // 0..1, as MuJoCo keeps its elevation data
  mjsHField* hf = mjs_addHField(spec);
  mjs_setName(hf->element, "terrain");
  hf->nrow = nrow, hf->ncol = ncol;
  hf->size[0] = 0.5 * (w.x_max - w.x_min), hf->size[1] = 0.5 * (w.y_max - w.y_min);
  hf->size[2] = range, hf->size[3] = 0.5;  // elevation range, base thickness [m]
  mjs_setFloat(hf->userdata, h.data(), static_cast<int>(h.size()));
  ground->type = mjGEOM_HFIELD;
  mjs_setString(ground->hfieldname, "terrain");
  ground->pos[0] = 0.5 * (w.x_min + w.x_max), ground->pos[1] = 0.5 * (w.y_min + w.y_max);
  // the field's surface one foot radius below the terrain, as the plane lies one radius below z = 0
  for (int leg = 1; leg <= 6; ++leg) {
    mjsElement* fe = mjs_findElement(spec, mjOBJ_GEOM, ("foot" + std::to_string(leg)).c_str());
    mjsGeom* foot = fe ? mjs_asGeom(fe) : nullptr;
    if (!foot) {
      if (error)
        *error = "the model has no geom \"foot" + std::to_string(leg) + "\" (write it with models/generate.py)";
      mj_deleteSpec(spec);
      return nullptr;
    }
    foot->size[0] = kHeightFieldFootRadius;
  }
  ground->pos[2] = lo - kHeightFieldFootRadius;
  mjModel* m = mj_compile(spec, nullptr);
  if (!m && error) *error = mjs_getError(spec);
  mj_deleteSpec(spec);
  return m;
}

std::vector<double> model_ground_heights(const mjModel* m, const std::vector<std::pair<double, double>>& xy) {
  std::vector<double> out;
  mjData* d = mj_makeData(m);
  mj_forward(m, d);
  const int ground = mj_name2id(m, mjOBJ_GEOM, "ground");
  for (const auto& [x, y] : xy) {
    const mjtNum top = 1000.0, pnt[3] = {x, y, top}, vec[3] = {0.0, 0.0, -1.0};
    const mjtNum dist = ground >= 0 ? mj_rayHfield(m, d, ground, pnt, vec, nullptr) : -1.0;
    out.push_back(dist >= 0 ? top - dist : std::nan(""));
  }
  mj_deleteData(d);
  return out;
}

void free_model(mjModel* m) {
  if (m) mj_deleteModel(m);
}

}  // namespace asv
