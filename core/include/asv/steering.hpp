// Tractor-trailer steering for the follow-the-leader gait (steering.c; eqs. 3.1-3.13).
// The driver orders the velocity of the steering point (the "head", HALFLENGTH ahead of the body
// centre); the body is turned towards the line from the footholds' centroid to the new head.
#pragma once

#include "asv/body_motion.hpp"
#include "asv/types.hpp"

namespace asv {

struct SteeringResult {
  OrderedRates ordered;               // body-frame vx, vy [m/s] and wz [rad/s] (not clamped: docs/conventions.md)
  Vec3 head;                          // current steering point, earth frame [m]
  Vec3 desired_head;                  // eq. 3.1-3.3
  double desired_yaw;                 // eq. 3.4 [rad]
  Eigen::Vector2d foothold_centroid;  // legs 3..6 (L2133)
};

// speed [m/s] and heading [rad, relative to body x, + left] of the steering point;
// footholds: the selected footholds fh of all legs, earth frame (only 3..6 are used).
SteeringResult steering_conversion(const Pose& pose, double speed, double heading, const PerLeg<Vec3>& footholds,
                                   double dt);

// Angle wrapped to (-pi, pi]
double wrap_angle(double a);

}  // namespace asv
