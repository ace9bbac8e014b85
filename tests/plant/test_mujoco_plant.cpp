// The physical plant in MuJoCo (vehicle/src/mujoco_plant.cpp, docs/dynamics.md) on the shipped model file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "asv/constants.hpp"
#include "asv/leg_kinematics.hpp"
#include "asv/mujoco_plant.hpp"
#include "asv/vehicle_model.hpp"

namespace asv {
namespace {

PerLeg<JointValues> stance() {
  PerLeg<JointValues> q;
  for (int leg = 1; leg <= kNumLegs; ++leg) q[leg - 1] = initial_joints(leg);
  return q;
}

TEST(MujocoPlant, LoadsTheShippedModelWithSeveralStepsPerTick) {
  MujocoPlantConfig c;
  c.dt = 0.01;
  MujocoPlant p(c);
  EXPECT_EQ(p.substeps(), 20);  // the model's step is 0.5 ms (models/generate.py TIMESTEP)
  EXPECT_DOUBLE_EQ(p.timestep(), 0.0005);
  EXPECT_NEAR(p.total_mass(), thesis::kVehicleMass, 1e-9);
  c.dt = 0.0123;  // not a multiple of the model's step: whole steps of dt / n
  MujocoPlant q(c);
  EXPECT_EQ(q.substeps(), 25);
  EXPECT_NEAR(q.timestep() * 25, 0.0123, 1e-15);
}

TEST(MujocoPlant, AMissingModelFileIsNamed) {
  MujocoPlantConfig c;
  c.model_path = "/nonexistent/asv.xml";
  try {
    MujocoPlant p(c);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::strstr(e.what(), "/nonexistent/asv.xml"), nullptr) << e.what();
  }
}

// Standing on six feet at init.c's stance: the ground's forces carry the weight (within 0.5 %), no slip, the body
// where it was put (the servos' sag and the contacts' give: millimetres), level.
TEST(MujocoPlant, StandingOnSixFeetTheContactForcesCarryTheWeight) {
  MujocoPlant p;
  const Pose pose;  // init pose: 1.6 m, level
  const PerLeg<JointValues> q = stance();
  p.reset(pose, q);
  plant_state_t s{};
  for (int k = 1; k <= 100; ++k) s = p.step(pose, q, k, 0.01 * k, 0);
  double fz = 0.0, fx = 0.0, fy = 0.0;
  for (int i = 0; i < kNumLegs; ++i) {
    EXPECT_TRUE(s.contact[i]) << "leg " << i + 1;
    EXPECT_GT(s.foot_force[i][2], 0.05 * thesis::kVehicleMass * thesis::kGravity) << "leg " << i + 1;
    fz += s.foot_force[i][2];
    fx += s.foot_force[i][0];
    fy += s.foot_force[i][1];
    // the servos' give sets up internal tangential forces between the feet, far inside the friction cone (0.8)
    EXPECT_LT(std::hypot(s.foot_force[i][0], s.foot_force[i][1]), 0.25 * s.foot_force[i][2]) << "leg " << i + 1;
  }
  const double weight = thesis::kVehicleMass * thesis::kGravity;
  std::printf("standing on six feet: vertical ground forces %.1f N for a weight of %.1f N, net horizontal %.2f N\n", fz,
              weight, std::hypot(fx, fy));
  EXPECT_NEAR(fz, weight, 0.005 * weight);
  EXPECT_LT(std::hypot(fx, fy), 0.005 * weight);  // at rest: no net horizontal force
  EXPECT_LT(s.max_slip, 1e-4);
  EXPECT_LT(s.position_error, 0.02);
  EXPECT_LT(s.attitude_error, 1.0 * 3.14159265358979 / 180.0);
  EXPECT_FALSE(s.tipped);
  // the d1 actuators carry the weight through the pantograph, F_d1 = 4 F_z by virtual work, less the weight of the
  // stages below them (thigh and shank: 60 % of a leg of 90 kg, docs/dynamics.md)
  double fd1 = 0.0;
  for (int i = 0; i < kNumLegs; ++i) fd1 += s.actuator_force[i][0];
  const double below = 6 * 0.6 * (0.2 * thesis::kVehicleMass / 6) * thesis::kGravity;
  EXPECT_NEAR(fd1, 4.0 * (fz - below), 0.02 * 4.0 * fz);
  // the measured joints: the setpoints within the servos' give (d1: the load over kp)
  for (int i = 0; i < kNumLegs; ++i) {
    EXPECT_NEAR(s.joints[i][0], q[i].d1, 1e-3);
    EXPECT_NEAR(s.joints[i][1], q[i].d2, 1e-4);
    EXPECT_NEAR(s.joints[i][2], q[i].theta, 1e-3);
  }
}

// The same setpoints give the same states, bit for bit (a sway of the body by its legs).
TEST(MujocoPlant, Deterministic) {
  auto run = [] {
    MujocoPlant p;
    const Pose pose;
    PerLeg<JointValues> q = stance();
    p.reset(pose, q);
    std::vector<plant_state_t> out;
    for (int k = 1; k <= 80; ++k) {
      PerLeg<JointValues> qk = q;
      for (int i = 0; i < kNumLegs; ++i) qk[i].d1 += 0.01 * std::sin(0.1 * k);
      out.push_back(p.step(pose, qk, k, 0.01 * k, 0));
    }
    return out;
  };
  const auto a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(std::memcmp(a[k].position, b[k].position, sizeof a[k].position), 0) << k;
    EXPECT_EQ(std::memcmp(a[k].foot_force, b[k].foot_force, sizeof a[k].foot_force), 0) << k;
    EXPECT_EQ(std::memcmp(a[k].joints, b[k].joints, sizeof a[k].joints), 0) << k;
  }
}

// Lifting three legs of a tripod: the other tripod carries the weight, the body stays (stability margin > 0).
TEST(MujocoPlant, ATripodCarriesTheWeight) {
  MujocoPlant p;
  const Pose pose;
  PerLeg<JointValues> q = stance();
  p.reset(pose, q);
  plant_state_t s{};
  for (int k = 1; k <= 100; ++k) {
    PerLeg<JointValues> qk = q;
    for (int leg : {2, 3, 6}) qk[leg - 1].d1 -= 0.05 * std::min(1.0, k / 20.0);  // 0.2 m foot lift
    s = p.step(pose, qk, k, 0.01 * k, 0);
  }
  double fz = 0.0;
  for (int leg : {1, 4, 5}) {
    EXPECT_TRUE(s.contact[leg - 1]);
    fz += s.foot_force[leg - 1][2];
  }
  for (int leg : {2, 3, 6}) EXPECT_FALSE(s.contact[leg - 1]);
  const double weight = thesis::kVehicleMass * thesis::kGravity;
  EXPECT_NEAR(fz, weight, 0.005 * weight);
  EXPECT_LT(s.position_error, 0.02);
  EXPECT_FALSE(s.tipped);
}

}  // namespace
}  // namespace asv
