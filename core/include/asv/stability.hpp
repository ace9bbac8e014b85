// Static stability margin of the walking machine. Thesis section II.D: static stability is kept by
// "maintaining the vertical projection of the vehicle's center of gravity within the polygon defined
// by the supporting legs" (Fig. 2.5); chapter VI names stability margins as a criterion to measure.
// The listing has no margin computation: this is the usual static stability margin, signed.
#pragma once

#include <Eigen/Dense>
#include <vector>

namespace asv {

// Convex hull (counter-clockwise, no repeated or collinear vertices) of 2-D points.
std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> points);

// Distance [m] from the CG's vertical projection (x, y) to the nearest edge of the support polygon
// (convex hull of the supporting feet's earth x, y): positive inside, 0 on an edge, negative outside.
// With fewer than 3 feet, or collinear feet (a degenerate hull: a point or a segment), the margin is
// minus the distance to the hull (<= 0). With no feet it is -infinity.
double stability_margin(const Eigen::Vector2d& cg, const std::vector<Eigen::Vector2d>& support_feet);

}  // namespace asv
