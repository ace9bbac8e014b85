// Tests for stability.{hpp,cpp}: static stability margin over the convex hull of the supporting feet.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "asv/stability.hpp"

namespace asv {
namespace {

using V2 = Eigen::Vector2d;

TEST(Stability, Square) {
  // square of side 2 centred at the origin, feet in a scrambled order
  const std::vector<V2> sq = {V2(1, 1), V2(-1, -1), V2(1, -1), V2(-1, 1)};
  EXPECT_NEAR(stability_margin(V2(0, 0), sq), 1.0, 1e-15);
  EXPECT_NEAR(stability_margin(V2(0.5, 0), sq), 0.5, 1e-15);
  EXPECT_NEAR(stability_margin(V2(0.5, -0.8), sq), 0.2, 1e-15);
  EXPECT_NEAR(stability_margin(V2(1, 0), sq), 0.0, 1e-15);              // on an edge
  EXPECT_NEAR(stability_margin(V2(1, 1), sq), 0.0, 1e-15);              // on a vertex
  EXPECT_NEAR(stability_margin(V2(2, 0), sq), -1.0, 1e-15);             // outside, facing an edge
  EXPECT_NEAR(stability_margin(V2(2, 2), sq), -std::sqrt(2.0), 1e-15);  // outside a corner
  EXPECT_NEAR(stability_margin(V2(0, -3.5), sq), -2.5, 1e-15);
}

TEST(Stability, TriangleAndInteriorFoot) {
  // right triangle (0,0) (4,0) (0,3): area 6, semi-perimeter 6, inradius 1 at the incentre (1, 1)
  std::vector<V2> tri = {V2(0, 0), V2(4, 0), V2(0, 3)};
  EXPECT_NEAR(stability_margin(V2(1, 1), tri), 1.0, 1e-15);
  EXPECT_NEAR(stability_margin(V2(1, 0.5), tri), 0.5, 1e-15);
  // (2, 1): hypotenuse 3x + 4y = 12 at distance |6 + 4 - 12|/5 = 0.4, less than y = 1 and x = 2
  EXPECT_NEAR(stability_margin(V2(2, 1), tri), 0.4, 1e-15);
  EXPECT_NEAR(stability_margin(V2(2, 1.5), tri), 0.0, 1e-15);  // on the hypotenuse
  EXPECT_NEAR(stability_margin(V2(5, 0), tri), -1.0, 1e-15);   // 1 m beyond vertex (4, 0)
  EXPECT_NEAR(stability_margin(V2(4, 3), tri), -2.4, 1e-15);   // |12 + 12 - 12|/5
  // a foot inside the triangle does not change the polygon
  tri.push_back(V2(1, 1));
  tri.push_back(V2(4, 0));  // duplicate
  EXPECT_NEAR(stability_margin(V2(1, 1), tri), 1.0, 1e-15);
  EXPECT_EQ(convex_hull(tri).size(), 3u);
}

TEST(Stability, TripodAtVolumeCentres) {
  // tripod (1, 4, 5) on the CWV centres: (1.55, 0.95), (0, -0.95), (-1.55, 0.95); CG at the origin.
  // Edge 1-5 (y = 0.95): 0.95. Edge 1-4: direction (-1.55, -1.90), length sqrt(6.0125) = 2.452040,
  // |cross((-1.55, -1.90), (-1.55, -0.95))| = |1.4725 - 2.945| = 1.4725, distance 1.4725/2.452040 = 0.600520.
  const std::vector<V2> feet = {V2(1.55, 0.95), V2(0, -0.95), V2(-1.55, 0.95)};
  EXPECT_NEAR(stability_margin(V2(0, 0), feet), 1.4725 / std::sqrt(6.0125), 1e-15);
  EXPECT_NEAR(stability_margin(V2(0, 0), feet), 0.600520, 1e-6);
  // all six feet: rectangle 3.10 x 1.90, margin at the centre = 0.95
  const std::vector<V2> six = {V2(1.55, 0.95), V2(1.55, -0.95), V2(0, 0.95),
                               V2(0, -0.95),   V2(-1.55, 0.95), V2(-1.55, -0.95)};
  EXPECT_NEAR(stability_margin(V2(0, 0), six), 0.95, 1e-15);
  EXPECT_NEAR(stability_margin(V2(1.0, 0.1), six), 0.55, 1e-15);
  EXPECT_EQ(convex_hull(six).size(), 4u);  // the middle feet lie on the hull's edges
}

TEST(Stability, FewerThanThreeOrCollinearFeet) {
  EXPECT_EQ(stability_margin(V2(0, 0), {}), -std::numeric_limits<double>::infinity());
  EXPECT_NEAR(stability_margin(V2(3, 4), {V2(0, 0)}), -5.0, 1e-15);
  EXPECT_NEAR(stability_margin(V2(0, 0), {V2(0, 0)}), 0.0, 1e-15);
  const std::vector<V2> two = {V2(0, 0), V2(2, 0)};
  EXPECT_NEAR(stability_margin(V2(1, 1), two), -1.0, 1e-15);
  EXPECT_NEAR(stability_margin(V2(1, 0), two), 0.0, 1e-15);   // on the segment
  EXPECT_NEAR(stability_margin(V2(5, 4), two), -5.0, 1e-15);  // beyond an end: to (2, 0)
  // three (and four) collinear feet: the hull is the segment (0,0)-(3,3)
  const std::vector<V2> line = {V2(1, 1), V2(0, 0), V2(3, 3), V2(2, 2)};
  EXPECT_NEAR(stability_margin(V2(2, 0), line), -std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(stability_margin(V2(1.5, 1.5), line), 0.0, 1e-15);
  EXPECT_NEAR(stability_margin(V2(-3, -4), line), -5.0, 1e-15);
  EXPECT_EQ(convex_hull(line).size(), 2u);
  for (const V2& cg : {V2(0.3, -2.0), V2(10, 10), V2(-1, 0.5)}) {
    EXPECT_LE(stability_margin(cg, two), 0.0);
    EXPECT_LE(stability_margin(cg, line), 0.0);
  }
}

}  // namespace
}  // namespace asv
