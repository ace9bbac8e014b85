// The calculation phase of walk.c's main loop, split the way the ASV's computers split it:
//  - WalkSupervisor: driver input (with FTL steering, steering.c) -> support plane (support.c) ->
//    body rates (body_rates.c) -> working-volume check (con_work_vol.c) -> optimal period
//    (opt_period.c) -> deceleration (decelerate.c) -> leg phases (leg_phase.c), plus the FTL
//    foothold-chain bookkeeping and the static stability margin;
//  - LegController (one per leg): foot trajectory (ft_traj.c) -> inverse kinematics (walk.c).
// Both are pure: the LCM nodes in supervisor/ and leg_controller/ only move their inputs and
// outputs. Leg state is mirrored in the supervisor (LegReport) so that it never lives only in a leg.
#pragma once

#include <cmath>
#include <memory>
#include <optional>

#include "asv/body_motion.hpp"
#include "asv/deceleration.hpp"
#include "asv/driver_input.hpp"
#include "asv/foot_trajectory.hpp"
#include "asv/leg_kinematics.hpp"
#include "asv/placing_sequence.hpp"
#include "asv/support_plane.hpp"
#include "asv/terrain_footing.hpp"
#include "asv/types.hpp"
#include "asv/working_volume.hpp"
#include "asv/zmp_limit.hpp"

namespace asv {

struct WalkConfig {
  double dt = thesis::kDeltaTime;
  WorkingVolumeMode working_volume = WorkingVolumeMode::Constrained;
  double min_period = thesis::kDefaultMinPeriod;
  DecelFactors decel_factors = DecelFactors::Listing;
  PeriodLaw period_law = PeriodLaw::Listing;
  SteeringLaw steering_law = SteeringLaw::Centroid;                  // FTL only
  SteeringCentroid steering_centroid = SteeringCentroid::Footholds;  // FTL: eq. 3.4's centroid (types.hpp)
  BodyMotionParams body;
  double beta = thesis::kBeta;
  CreepGait creep;  // the creep gait's sequence and placing offset (docs/creep.md)
  ZmpLaw zmp;       // decel_law, stability, zmp_margin_min (zmp_limit.hpp; docs/dynamics.md)
  // On a terrain (docs/terrain.md "The controller on terrain"): the support plane fitted through the supporting feet
  // (FittedSupportPlane instead of LevelGround), the working volumes shifted for the slope (slope_volumes), and
  // init.c's stance standing on the ground (each foot at stance_ground of its leg). Off: support.c's level ground.
  bool terrain = false;
  PerLeg<double> stance_ground{};  // with terrain: the ground's height under init.c's six footholds [m]
};

// What the supervisor knows of a leg: its last reported trajectory state.
struct LegReport {
  FootState state;
  int64_t tick = 0;  // tick of the report (0: the initial state of init.c)
  bool valid = true;
};

// The figures of the non-default laws in one tick (docs/trace_format.md "The law group"); NaN where
// the law is not on, or not in force this tick (the wave gait has no steering law).
struct LawFigures {
  double max_excursion = std::nan("");     // minmax: the largest foot excursion from its volume centre [m]
  double objective = std::nan("");         // minmax: that excursion as a share of the half-width
  int worst_leg = 0;                       // minmax: its leg (0: none)
  double yaw_offset = std::nan("");        // minmax: its desired yaw minus the centroid law's [rad]
  double predicted_margin = std::nan("");  // stability: the look-ahead's smallest static margin [m]
  double target_period = std::nan("");     // stability: the largest feasible period before the rise limit [s]
};

// Everything one tick produces for the legs and for BODY_STATE.
struct SupervisorTick {
  int64_t tick = 0;
  double t = 0.0;
  Gait gait = Gait::Wave;
  bool reset = false;  // the tick began with init.c
  Pose pose;
  Mat4 h = Mat4::Identity(), invh = Mat4::Identity();
  BodyRates ordered;  // regulators + driver (after steering conversion in FTL)
  BodyRates rates;    // actual, after deceleration
  Vec3 earth_velocity = Vec3::Zero();
  double period = thesis::kLongTime;
  WaveDirection direction = WaveDirection::Forward;
  double body_phase = 0.0;
  PerLeg<double> phase{};
  bool warn_cwv = false;
  bool warn_decel = false;
  PerLeg<Vec3> follow_target{};  // FTL: the foothold legs 3..6 must step into (oldfh of leg i-2)
  bool containment = false;      // ORDER_HOLD for every leg (docs/fault_tolerance.md)
  PerLeg<bool> rebuild{};        // ORDER_REBUILD: the leg was locked (silent) in the last tick
  LawFigures law;                // the non-default laws' figures
  ZmpLimitResult zmp;            // with decel_law or stability "zmp" (zmp_limit.hpp); zero otherwise
};

// What a restarted supervisor rebuilds WalkSupervisor from (docs/fault_tolerance.md "Supervisor
// restart"): the state after tick `tick` as its last BODY_STATE / LEG_COMMAND carried it, and the
// legs' own last states. The body rates are not in it: while no supervisor ran, every leg held and
// the body stood, so the rebuilt body starts from rest.
struct WalkSnapshot {
  int64_t tick = 0;
  Gait gait = Gait::Wave;
  Pose pose;
  double period = thesis::kLongTime;
  WaveDirection direction = WaveDirection::Forward;
  double body_phase = 0.0;
  PerLeg<double> phase{};  // the leg phases of that tick (leg_phase.c), as commanded
  PerLeg<LegReport> legs{};
};

class WalkSupervisor {
 public:
  WalkSupervisor(const WalkConfig& config, Gait gait,
                 std::shared_ptr<const SupportPlaneModel> ground = std::make_shared<LevelGround>());

  // init.c: body at H0, level, at rest; phases, footholds and feet as initialised there.
  void reset(Gait gait);

  // One tick with the active (clamped, finite) driver input. A Reset input re-initialises first
  // (the caller passes it only in the tick where it becomes active). Uses the leg reports of the
  // previous tick, as walk.c uses last tick's foot positions.
  SupervisorTick step(const DriverInput& input);

  // A leg's state after this tick (from LEG_STATE_n).
  void update_leg(int leg, const FootState& state, int64_t tick);

  // Static stability margin of the current pose over the legs now in support [m], without the
  // legs in `exclude_mask` (bit leg-1: faulty legs do not count as support).
  double stability_margin(int exclude_mask = 0) const;
  int supporting_mask() const;

  // Containment (docs/fault_tolerance.md): from the next step on, zero ordered rates (the body
  // stops through the rate filters only), the body phase and every leg phase frozen, the period
  // kept, and SupervisorTick::containment set (ORDER_HOLD). Notes which tripod is supporting.
  void begin_containment();
  // Ends containment with the planned resume: the body phase is set so that the tripod that was
  // in the air at begin_containment() (put down short of its footholds) is at the start of its
  // transfer (phase BETA forward, 0 backward) and lifts first to finish that step; the other
  // starts its support phase. With nobody in the air, the supporting leg nearest the end of its
  // support phase lifts first (docs/fault_tolerance.md).
  void resume();
  bool containment() const { return containment_; }
  int resume_leg() const { return resume_leg_; }  // a leg of the tripod that lifts first
  // A leg whose state did not come for the last tick: its actuators hold (hydraulic lock), so its
  // foot is fixed in the body frame; the next step() moves the supervisor's copy with the body (a
  // foot in support is dragged; its foothold is where it now stands). Cleared by each step().
  void set_locked(int leg);
  // A restarted supervisor (walk_restore.cpp): takes the state of `s` (body at rest, no
  // containment, nothing locked); the caller begins the containment that ends with the planned
  // resume. Throws std::invalid_argument on a snapshot that cannot be walked on from.
  void restore(const WalkSnapshot& s);

  const WalkConfig& config() const { return config_; }
  Gait gait() const { return gait_; }
  int64_t tick() const { return tick_; }
  const Pose& pose() const { return pose_; }
  const LegReport& leg(int leg) const { return legs_[leg - 1]; }
  const PerLeg<WorkingVolume>& volumes() const { return cwv_; }

 private:
  // walk_zmp.cpp: config_.zmp applied to the tick's rates after decelerate.c (zmp_limit.hpp); fills `out`
  BodyRates zmp_limit_tick(const BodyMotionStep& body, const SupportPlane& plane, const Deceleration& dec,
                           ZmpLimitResult& out) const;
  void stand_on_ground();  // terrain: init.c's stance at stance_ground (docs/terrain.md)
  WalkConfig config_;
  std::shared_ptr<const SupportPlaneModel> ground_;
  PerLeg<WorkingVolume> cwv_;
  PerLeg<double> rel_phase_{};
  Gait gait_ = Gait::Wave;
  int64_t tick_ = 0;
  Pose pose_;
  BodyRates rates_;
  double body_phase_ = 0.0;
  WaveDirection direction_ = WaveDirection::Forward;
  double period_ = thesis::kLongTime;
  double yaw_offset_ = 0.0;  // the minmax law's last heading offset from the centroid law's [rad]
  PerLeg<double> phase_{};   // leg phases of the last tick (init.c: the relative phases)
  PerLeg<LegReport> legs_{};
  bool containment_ = false;
  int resume_leg_ = 1;  // a leg of the tripod that lifts first at the resume
  int air_leg_ = 0;     // a leg of the tripod in the air at the fault (0: none)
  SubPhase air_sub_ = SubPhase::Support;
  PerLeg<bool> locked_{};
};

// The pose whose body -> earth transform is `h` (eq. 3.20; the inverse of body_motion's H).
Pose pose_from_h(const Mat4& h);

// Input of one leg for one tick (the leg's part of LEG_COMMAND).
struct LegTickCommand {
  int64_t tick = 0;
  Gait gait = Gait::Wave;
  WorkingVolumeMode working_volume = WorkingVolumeMode::Constrained;
  bool reset = false;
  Mat4 h = Mat4::Identity(), invh = Mat4::Identity();
  BodyRates rates;
  double period = thesis::kLongTime;
  double phase = 0.0;
  Vec3 follow_target = Vec3::Constant(std::nan(""));  // NaN: none (legs 1, 2 choose their own)
  double dt = thesis::kDeltaTime;
  bool hold = false;              // ORDER_HOLD: hold_trajectory() instead of foot_trajectory()
  bool rebuild = false;           // ORDER_REBUILD: take the state from `echo` first (implies hold)
  std::optional<FootState> echo;  // the supervisor's copy of this leg's last state
  // On a terrain (terrain_footing.hpp): the map, the plant's contact of the last tick; the foot touches down by
  // contact, footholds are searched on the map, the volume is shifted for the slope, and a reset takes the echo
  // (init.c's stance on the ground, from the supervisor). nullopt: the listing's level ground.
  std::optional<TerrainFootInput> terrain;
  // The path of a foot in the air (foot_trajectory.hpp): the listing's, or the smooth swing (level ground only). It
  // is the leg controller's option (LegNodeOptions), not part of LEG_COMMAND.
  SwingProfile swing = SwingProfile::Listing;
};

// One leg's part of a tick, with the supervisor's copy of its last state as the echo: what
// LEG_COMMAND carries for that leg, without LCM (in-process loops, tests).
LegTickCommand leg_tick_command(const SupervisorTick& tick, const WalkSupervisor& sup, int leg);

struct LegTickResult {
  FootState state;
  JointValues joints;
  std::optional<Linkage> linkage;
  bool outside_cwv = false;
  bool beyond_limits = false;
  bool ik_domain_error = false;
  bool rebuilt = false;       // the state was taken from the command's echo (fresh process)
  TerrainFootReport terrain;  // on a terrain: this tick's probe, touchdown or touchdown fault
};

class LegController {
 public:
  explicit LegController(int leg);
  int leg() const { return leg_; }
  bool has_state() const { return state_.has_value(); }
  const std::optional<FootState>& state() const { return state_; }
  LegTickResult step(const LegTickCommand& cmd);
  // Forget the state: the next step() rebuilds it from the command's echo (a gap in the commands).
  void forget() { state_.reset(); }

 private:
  int leg_;
  std::optional<FootState> state_;
};

}  // namespace asv
