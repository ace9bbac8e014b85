// Foot trajectory of one leg (ft_traj.c; thesis IV.D, figs. 4.11-4.16): support keeps the foot
// fixed on the ground; lift-off raises it by FOOTLIFTHEIGHT; transfer carries it to the target
// foothold at constant height; placement lowers it by FOOTLIFTHEIGHT. Each sub-phase moves the
// foot toward its target by dt / (time left in the sub-phase), and snaps onto it in the last tick.
#pragma once

#include "asv/types.hpp"
#include "asv/working_volume.hpp"

namespace asv {

// All state of one leg's trajectory. The listing keeps it in static arrays of ft_traj.c and walk.c;
// here it is one value, so that it can be sent, echoed and rebuilt (see docs/state_machines.md).
struct FootState {
  SubPhase sub = SubPhase::Support;  // sub-phase of the last tick
  Vec3 foot_earth = Vec3::Zero();    // footpos [m]
  Vec3 foot_body = Vec3::Zero();     // b_footpos [m]
  Vec3 target = Vec3::Zero();        // d_footpos of the current sub-phase, earth frame [m]
  Vec3 foothold = Vec3::Zero();      // fh: the selected foothold, earth frame [m]
  Vec3 old_foothold = Vec3::Zero();  // oldfh: the foothold abandoned at the last transfer start [m]
};

// The initial state of init.c: body-frame foot at the volume centre, earth foot on fh
// (centre +- LENGTH/12 in x), oldfh = fh - LENGTH/3 in x.
FootState initial_foot_state(int leg);

// The foot's path in the air. Listing: ft_traj.c, each sub-phase at one constant speed toward its target (a velocity
// step at lift-off and at the start of the transfer, touchdown at the full placement speed). Smooth (not in the
// listing; docs/dynamics.md "A smooth swing"): the same phases and footholds, but the height is the ground plus
// FOOTLIFTHEIGHT sin^2(pi u) over the whole transfer (u: the transfer phase, 0 at lift-off, 1 at touchdown), and the
// foot goes over the ground on a minimum-jerk path from the end of the lift (END_LIFT_PHASE) to touchdown; so it
// leaves and meets the ground at rest. For level ground (the terrain trajectory keeps the listing's).
enum class SwingProfile { Listing, Smooth };
const char* to_string(SwingProfile p);  // "listing", "smooth"

struct FootTickInput {
  Gait gait = Gait::Wave;
  Mat4 h = Mat4::Identity();  // body -> earth after this tick's body motion
  Mat4 invh = Mat4::Identity();
  BodyRates rates;  // after deceleration
  double period = thesis::kLongTime;
  double phase = 0.0;                 // this leg's phase
  WorkingVolume cwv;                  // this leg's constrained working volume (wave touchdown)
  Vec3 follow_target = Vec3::Zero();  // FTL, legs 3..6: oldfh of leg i-2
  double ground_z = 0.0;              // height of the ground under the foot (level ground: 0)
  double dt = thesis::kDeltaTime;
  double beta = thesis::kBeta;
  SwingProfile swing = SwingProfile::Listing;
};

// One tick of foot_trajectory() for leg `leg` (1..6); returns the new state.
FootState foot_trajectory(int leg, const FootState& previous, const FootTickInput& in);

// The pieces of ft_traj.c that the terrain trajectory (terrain_footing.hpp) shares with the listing's:
// approach moves `value` toward `target` by dt / remaining of the way, or snaps in the last increment;
// liftoff_step is lift_trajectory: on the first lift-off tick the target is FOOTLIFTHEIGHT above the foot, and z
// approaches it by the end of the lift (transfer phase kEndLiftPhase).
double approach(double value, double target, double dt, double remaining);
// The minimum-jerk path's share of the way, 10 s^3 - 15 s^4 + 6 s^5 for s in [0, 1] (0 before, 1 after), and the
// share of the way left that it covers from s0 to s1 (1 once s1 >= 1): for a straight path (s) that is approach()'s
// dt / remaining, so a target that moves is followed as approach() follows it.
double min_jerk(double s);
double min_jerk_share(double s0, double s1);
void liftoff_step(FootState& s, bool first, double trans_time, double transfer_phase, double dt);

// A foot stands on its foothold fh when it is within this distance of it (x, y): an FTL step that
// ends a few tens of um short of fh (the placement began before the transfer's last increment)
// is a step onto fh; one a containment put down short of fh is centimetres off.
constexpr double kOnFootholdTolerance = 1e-3;  // [m]
bool stands_on_foothold(const FootState& s);

// Containment (docs/fault_tolerance.md): the listing's placement speed for a cycle period T,
// FOOTLIFTHEIGHT / ((1 - BEGIN_PLACE_PHASE)(1 - BETA)|T|) (ft_traj.c placement_trajectory), with |T|
// clamped to [kDefaultMinPeriod, 10 s] so that a standing period still gives a finite speed [m/s].
double hold_placement_speed(double period, double beta = thesis::kBeta);

// One tick of a held leg (ORDER_HOLD, or a leg controller that hears no command): a supporting
// foot stays where it stands; a foot in the air goes straight down from where it is (earth x, y
// kept) at `speed` and, on the ground, is in support. Its foothold fh is kept: in FTL the
// interrupted step goes on to it at the resume (foot_trajectory()).
// Uses in.h, in.invh, in.dt and in.ground_z of `in`.
FootState hold_trajectory(const FootState& previous, const FootTickInput& in, double speed);

}  // namespace asv
