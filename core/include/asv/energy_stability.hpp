// The energy stability margin (Messuri and Klein, 1985, the measure of the ASV's group): the work needed to tip the
// machine over the weakest edge of its support polygon, i.e. to raise its centre of gravity from where it is to the
// top of the circle it describes about that edge. Unlike the projected static margin (stability.hpp) it sees the
// height of the CG and the slope of the edges: on a slope the downhill edges cost less. Pure.
#pragma once

#include <vector>

#include "asv/types.hpp"

namespace asv {

// The normalised margin [m] (the energy divided by m·g): over the edges of the support polygon (the convex hull of
// the supporting feet's x, y, each vertex at its foot's 3-D position), min of z_top - z_cg, where the edge's axis
// runs through its two feet (unit e), the CG turns about it on a circle of radius R (its distance from the axis)
// and the circle's top is z_top = z_q + R·sqrt(1 - e_z²) (q: the CG's foot point on the axis). An edge the CG's
// vertical projection is already outside of counts negative (-(z_top - z_cg)). Fewer than 3 feet, or collinear
// ones: 0 (nothing to tip against); no feet: -infinity.
double normalized_energy_stability_margin(const Vec3& cg, const std::vector<Vec3>& support_feet);

// The energy stability margin [J]: the normalised margin times mass·g (thesis ch. II: 2700 kg).
inline double energy_stability_margin(const Vec3& cg, const std::vector<Vec3>& feet,
                                      double mass = thesis::kVehicleMass) {
  return mass * thesis::kGravity * normalized_energy_stability_margin(cg, feet);
}

}  // namespace asv
