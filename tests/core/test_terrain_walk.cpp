// The controller on a terrain, in process (docs/terrain.md "The controller on terrain"): the walk loop of asv_sim
// (WalkSupervisor, six LegControllers) with the kinematic plant on the true terrain (VehicleModel) giving each
// tick's contact to the legs of the next, and the elevation map fused from the rangefinder's scans, as the terrain
// model builds it. On a 10 deg slope the body settles parallel to the support plane at the nominal height and every
// supporting foot stands on the true ground.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "asv/elevation_map.hpp"
#include "asv/leg_phase.hpp"
#include "asv/rangefinder.hpp"
#include "asv/vehicle_model.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct TerrainRun {
  double max_attitude_error = 0.0;     // after the settling time: |body attitude - the slope's| [rad]
  double max_height_error = 0.0;       // |height above the support plane - H0| [m]
  double max_support_clearance = 0.0;  // supporting feet: |foot z - true ground| (the plant's) [m]
  double distance = 0.0;               // body x, y travelled [m]
  int probes = 0, not_found = 0, touchdowns = 0, faults = 0;
  PerLeg<int> probes_per_leg{};
};

TerrainRun walk(const TerrainSpec& spec, Gait gait, double expected_roll, double expected_pitch, double seconds,
                double settle = 3.0) {
  const auto truth = std::make_shared<const Terrain>(spec);
  WalkConfig cfg;
  cfg.terrain = true;
  for (int leg = 1; leg <= kNumLegs; ++leg) {
    const Vec3 f = initial_foot_state(leg).foothold;
    cfg.stance_ground[leg - 1] = truth->height(f.x(), f.y());
  }
  WalkSupervisor sup(cfg, gait);
  std::vector<LegController> legs;
  for (int leg = 1; leg <= kNumLegs; ++leg) legs.emplace_back(leg);
  VehicleConfig vc;
  vc.terrain = truth;
  VehicleModel plant(vc);
  const Rangefinder rf;
  ElevationMap map;
  const FittedSupportPlane fit;
  DriverInput in;
  in.kind = DriverInput::Kind::Motion;
  in.gait = gait;
  if (gait == Gait::Wave)
    in.vx = 0.5;
  else
    in.speed = 0.5;
  PerLeg<bool> contact{};
  PerLeg<double> clearance{};
  TerrainRun out;
  const int64_t ticks = std::llround(seconds / cfg.dt);
  for (int64_t k = 1; k <= ticks; ++k) {
    const SupervisorTick t = sup.step(in);
    PerLeg<std::optional<JointValues>> joints{};
    for (int leg = 1; leg <= kNumLegs; ++leg) {
      LegTickCommand c = leg_tick_command(t, sup, leg);
      TerrainFootInput tf;
      tf.map = &map;
      if (k > 1) tf.contact = contact[leg - 1], tf.clearance = clearance[leg - 1];
      c.terrain = tf;
      const LegTickResult r = legs[leg - 1].step(c);
      sup.update_leg(leg, r.state, t.tick);
      joints[leg - 1] = r.joints;
      if (r.terrain.probe) {
        ++out.probes, ++out.probes_per_leg[leg - 1];
        out.not_found += !r.terrain.probe->found;
      }
      if (std::getenv("ASV_TERRAIN_WALK_DEBUG") && (r.terrain.probe || r.terrain.touched_down || r.terrain.fault)) {
        const Vec3 f = r.state.foot_earth;
        std::printf("  %5.2f leg %d %s%s%s foot %.3f %.3f %.3f fh %.3f %.3f %.3f true %.3f\n", k * cfg.dt, leg,
                    r.terrain.probe ? (r.terrain.probe->found ? "probe " : "probe-none ") : "",
                    r.terrain.touched_down ? "down " : "", r.terrain.fault ? "FAULT " : "", f.x(), f.y(), f.z(),
                    r.state.foothold.x(), r.state.foothold.y(), r.state.foothold.z(), truth->height(f.x(), f.y()));
      }
      out.touchdowns += r.terrain.touched_down;
      out.faults += r.terrain.fault;
    }
    const VehicleSnapshot s = plant.step(t.pose, joints, t.reset);
    contact = s.contact, clearance = s.clearance;
    for (int i = 0; i < kNumLegs; ++i)
      if (sup.leg(i + 1).state.sub == SubPhase::Support)
        out.max_support_clearance = std::max(out.max_support_clearance, std::abs(s.clearance[i]));
    if (k % rf.every(cfg.dt) == 0) {  // the terrain model: a scan of the pose of tick k, fused before tick k+1
      map.forget_far(t.pose.position.x(), t.pose.position.y());
      map.fuse(rf.scan(t.pose, *truth, k), rf.config().range_sigma);
    }
    if (std::getenv("ASV_TERRAIN_WALK_DEBUG") && k % 20 == 0)
      std::printf("%5.2f pos %.3f %.3f %.3f rpy %.4f %.4f %.4f period %.3f\n", k * cfg.dt, t.pose.position.x(),
                  t.pose.position.y(), t.pose.position.z(), t.pose.roll, t.pose.pitch, t.pose.yaw, t.period);
    if (k * cfg.dt < settle) continue;
    // parallel: the angle between the body's z axis and the slope's normal (whatever the heading)
    const Vec3 body_z = t.h.block<3, 1>(0, 2);
    const Vec3 n = truth->normal(t.pose.position.x(), t.pose.position.y());
    out.max_attitude_error = std::max(out.max_attitude_error, std::acos(std::clamp(body_z.dot(n), -1.0, 1.0)));
    if (gait == Gait::Wave)  // walking straight: roll and pitch are the slope's
      out.max_attitude_error = std::max(
          {out.max_attitude_error, std::abs(t.pose.roll - expected_roll), std::abs(t.pose.pitch - expected_pitch)});
    PerLeg<Vec3> feet;
    PerLeg<bool> supporting;
    for (int i = 0; i < kNumLegs; ++i)
      feet[i] = sup.leg(i + 1).state.foot_earth, supporting[i] = sup.leg(i + 1).state.sub == SubPhase::Support;
    const double h = fit.estimate(feet, supporting).height_of(t.pose.position);
    out.max_height_error = std::max(out.max_height_error, std::abs(h - thesis::kH0));
  }
  out.distance = sup.pose().position.head<2>().norm();
  if (std::getenv("ASV_TERRAIN_WALK_DEBUG"))
    std::printf(
        "attitude %.3g rad, height %.3g m, support clearance %.3g m, distance %.3f m, probes %d (none %d), "
        "touchdowns %d, faults %d\n",
        out.max_attitude_error, out.max_height_error, out.max_support_clearance, out.distance, out.probes,
        out.not_found, out.touchdowns, out.faults);
  return out;
}

TerrainSpec slope(double pitch, double roll) {
  TerrainSpec s;
  s.kind = TerrainSpec::Kind::Slope;
  s.pitch = pitch, s.roll = roll;
  return s;
}

// Tolerances (docs/terrain.md "The controller on terrain"): after 3 s the body is parallel to the slope within
// 0.1 deg and at H0 above the support plane within 1 mm; every supporting foot within 5 mm of the true ground
// (measured: 1e-5 rad, 5e-7 m and 2e-15 m).
constexpr double kAttitudeTolerance = 0.1 * kDeg, kHeightTolerance = 0.001, kFootTolerance = 0.005;

TEST(TerrainWalk, WaveUpATenDegreeSlopeSettlesParallelToIt) {
  const TerrainRun r = walk(slope(10 * kDeg, 0.0), Gait::Wave, 0.0, -10 * kDeg, 12.0);
  EXPECT_LT(r.max_attitude_error, kAttitudeTolerance);
  EXPECT_LT(r.max_height_error, kHeightTolerance);
  EXPECT_LT(r.max_support_clearance, kFootTolerance);
  EXPECT_GT(r.distance, 3.0);
  EXPECT_EQ(r.faults, 0);
  EXPECT_GT(r.touchdowns, 20);
  for (int i = 0; i < kNumLegs; ++i) EXPECT_GT(r.probes_per_leg[i], 0) << "leg " << i + 1;  // every wave leg probes
}

TEST(TerrainWalk, WaveAcrossATenDegreeSlopeSettlesParallelToIt) {
  // the ground rises along +y: the body rolls so that its y axis points up the slope
  const TerrainRun r = walk(slope(0.0, 10 * kDeg), Gait::Wave, 10 * kDeg, 0.0, 12.0);
  EXPECT_LT(r.max_attitude_error, kAttitudeTolerance);
  EXPECT_LT(r.max_height_error, kHeightTolerance);
  EXPECT_LT(r.max_support_clearance, kFootTolerance);
  EXPECT_EQ(r.faults, 0);
}

TEST(TerrainWalk, FollowTheLeaderUpTheSlopeProbesOnlyWithTheFrontLegs) {
  const TerrainRun r = walk(slope(10 * kDeg, 0.0), Gait::Ftl, 0.0, -10 * kDeg, 12.0);
  EXPECT_LT(r.max_attitude_error, kAttitudeTolerance);
  EXPECT_LT(r.max_support_clearance, kFootTolerance);
  EXPECT_EQ(r.faults, 0);
  EXPECT_GT(r.probes_per_leg[0] + r.probes_per_leg[1], 4);
  for (int i = 2; i < kNumLegs; ++i) EXPECT_EQ(r.probes_per_leg[i], 0) << "leg " << i + 1;
}

}  // namespace
}  // namespace asv
