// The minmax steering law of the follow-the-leader gait (steering_law "minmax"; docs/reproduction.md
// "The laws"), after the thesis's chapter VI: "a different method for body steering which minimizes the
// maximum leg excursions".
//
// The driver still orders the steering point's velocity (speed and heading, as steering.c): the new head
// is where eqs. 3.1-3.3 put it. Of the body poses that keep the head there, the law takes the heading
// (and with it the body centre, HALFLENGTH behind the head) that minimises the largest leg excursion over
// the feet that count: every supporting foot, and the foothold of every leg in the air (for a middle or
// rear leg still in lift-off, the foothold it will step into). A foot's excursion is its distance from
// its working volume's centre, x and y, as a share of the volume's half-width along that axis (1: on a
// face), the larger of the two. The heading is searched within yaw_window of the centroid law's
// (eq. 3.4), with a small preference for it where the objective is flat; eqs. 3.5-3.13 then give the
// ordered rates, as in steering.c.
//
// The law also chooses where the front legs put their new footholds (body placement alone leaves little
// room: the followers step where the front legs stood). A foothold chosen by a front leg is stood on by
// that leg, then by the middle leg behind it, then by the rear one (ft_traj.c's chain). With the present
// body rates held, the law predicts the body's pose at each of those six touchdowns and lift-offs
// (from the relative phases and the period) and takes the ground point whose largest excursion over
// the six, each in its own leg's volume, is smallest. The listing's foothold (ft_traj.c) is the start of
// the search, and it is kept unless the search does better.
#pragma once

#include "asv/steering.hpp"
#include "asv/types.hpp"
#include "asv/working_volume.hpp"

namespace asv {

struct MinmaxConfig {
  double yaw_window = 0.3;           // the heading is searched within this of the centroid law's [rad]
  double tie_weight = 1e-3;          // excursion per rad of heading away from the centroid law's: breaks flat ties
  int scan = 13;                     // coarse samples of the window, before the golden-section refinement
  int refine = 24;                   // golden-section steps
  double foothold_step = 0.4;        // the front foothold search's first step [m]
  double foothold_tolerance = 1e-3;  // ... and its last [m]
};

// A foot's excursion from its volume's centre (x and y, each as a share of the half-width; the larger).
double excursion_share(const WorkingVolume& v, const Vec3& foot_body);

struct MinmaxSteeringResult {
  SteeringResult steering;   // as steering.c's, with the minmax heading as desired_yaw
  double centroid_yaw = 0;   // the centroid law's desired yaw (eq. 3.4) [rad]
  double objective = 0;      // the largest excursion at the chosen pose (share of the half-width)
  double max_excursion = 0;  // the distance of that foot from its volume centre, x and y [m]
  int worst_leg = 0;         // the leg of that foot (0: no foot counted)
};

// points: each leg's point in the earth frame (see above); counts: whether it counts.
MinmaxSteeringResult minmax_steering(const Pose& pose, double speed, double heading, const PerLeg<Vec3>& footholds,
                                     const PerLeg<Vec3>& points, const PerLeg<bool>& counts,
                                     const PerLeg<WorkingVolume>& cwv, double dt, const MinmaxConfig& cfg = {});

// The planar pose after `tau` seconds with the body rates held (x, y, yaw; the rest kept).
Pose predicted_pose(const Pose& pose, const BodyRates& rates, double tau);

// Times from now of the six stances on a foothold a front leg takes now [s]: the leader's touchdown
// and lift-off, then its follower's (leg + 2), then the rear leg's (leg + 4). `phase`: the leader's phase
// now; `rel`: the relative phases (init.c); `period`: |T| [s].
std::array<double, 6> front_foothold_stances(int leg, double phase, const PerLeg<double>& rel, double period,
                                             double beta = thesis::kBeta);

struct FrontFoothold {
  Vec3 foothold = Vec3::Zero();  // earth frame [m]
  double objective = 0;          // its largest excursion over the six stances
  double listing_objective = 0;  // the listing's foothold's
};

// The front foothold of leg 1 or 2 (see above). `pose`, `rates`: this tick's (after the body motion).
FrontFoothold minmax_front_foothold(int leg, const Pose& pose, const BodyRates& rates, double phase,
                                    const PerLeg<double>& rel, double period, const PerLeg<WorkingVolume>& cwv,
                                    const MinmaxConfig& cfg = {}, double beta = thesis::kBeta);

}  // namespace asv
