// The VehicleNode over LCM's memq:// with the real nodes (supervisor, six LegNodes, recorder):
// a VEHICLE_STATE for every tick with zero slip while the lockstep run (vehicle acknowledging)
// completes; reset; malformed and invalid input counted and dropped.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <vector>

#include "asv/body_state_t.hpp"
#include "asv/driver_command_t.hpp"
#include "asv/leg_node.hpp"
#include "asv/messages.hpp"
#include "asv/recorder_node.hpp"
#include "asv/supervisor_node.hpp"
#include "asv/tick_ack_t.hpp"
#include "asv/vehicle_node.hpp"
#include "asv/vehicle_state_t.hpp"

namespace asv {
namespace {

struct Probe {
  explicit Probe(lcm::LCM& lcm) : subs(lcm, counters) {
    subs.on<vehicle_state_t>("VEHICLE_STATE",
                             [this](const vehicle_state_t& v, const std::string&) { vehicle.push_back(v); });
    subs.on<body_state_t>("BODY_STATE", [this](const body_state_t& b, const std::string&) { bodies.push_back(b); });
    subs.on<tick_ack_t>("TICK_ACK", [this](const tick_ack_t& a, const std::string&) {
      if (get_text(a.node) == "vehicle") ++vehicle_acks;
    });
    for (int leg = 1; leg <= 6; ++leg)
      subs.on<leg_state_t>(leg_state_channel(leg), [this](const leg_state_t& l, const std::string&) {
        if (l.tick >= 1 && l.tick <= 100000 && l.leg >= 1 && l.leg <= 6) {
          if (static_cast<int64_t>(legs.size()) < l.tick) legs.resize(l.tick);
          legs[l.tick - 1][l.leg - 1] = l;
        }
      });
  }
  MessageCounters counters;
  Subscriptions subs;
  std::vector<vehicle_state_t> vehicle;
  std::vector<body_state_t> bodies;
  std::vector<std::array<leg_state_t, 6>> legs;  // by tick
  int vehicle_acks = 0;
};

struct Set {
  explicit Set(std::vector<ScenarioCommand> commands, int64_t ticks, bool vehicle_acks = true)
      : lcm("memq://"), probe(lcm), recorder(lcm, RecorderOptions{}) {
    VehicleNodeOptions vo;
    vo.acknowledge = vehicle_acks;
    vehicle = std::make_unique<VehicleNode>(lcm, vo);
    for (int leg = 1; leg <= 6; ++leg) legs.push_back(std::make_unique<LegNode>(lcm, leg));
    SupervisorOptions o;
    o.commands = std::move(commands);
    o.run_ticks = ticks;
    o.ack_nodes = {"recorder", "vehicle"};
    sup = std::make_unique<SupervisorNode>(lcm, o);
  }
  void run_to(int64_t tick) {
    if (!sup->finished() && sup->tick() == 0) sup->start();
    while (!sup->finished() && sup->completed() < tick) ASSERT_GT(lcm.handleTimeout(1000), 0) << sup->waiting_for();
  }
  lcm::LCM lcm;
  Probe probe;
  RecorderNode recorder;
  std::unique_ptr<VehicleNode> vehicle;
  std::vector<std::unique_ptr<LegNode>> legs;
  std::unique_ptr<SupervisorNode> sup;
};

ScenarioCommand wave(double t, double vx) {
  DriverInput in;
  in.gait = Gait::Wave;
  in.vx = vx;
  return ScenarioCommand{t, in, 0};
}

// Every tick: a VEHICLE_STATE, zero slip, every controller alive, contacts = the supporting legs
// (and a placing or lifting foot inside the 1 mm band), the measured foot = the leg's.
void expect_healthy(const Set& s, int64_t ticks) {
  ASSERT_EQ(static_cast<int64_t>(s.probe.vehicle.size()), ticks);
  ASSERT_GE(static_cast<int64_t>(s.probe.legs.size()), ticks);
  for (int64_t k = 1; k <= ticks; ++k) {
    const vehicle_state_t& v = s.probe.vehicle[k - 1];
    ASSERT_EQ(v.tick, k);
    EXPECT_NEAR(v.t, k * 0.01, 1e-9);
    EXPECT_LE(v.max_slip, 1e-6) << "tick " << k;
    for (int i = 0; i < 6; ++i) {
      const leg_state_t& l = s.probe.legs[k - 1][i];
      EXPECT_TRUE(v.controller_alive[i]) << "tick " << k;
      EXPECT_EQ(v.joints[i][0], l.d1);
      EXPECT_EQ(v.joints[i][1], l.d2);
      EXPECT_EQ(v.joints[i][2], l.theta);
      for (int j = 0; j < 3; ++j)
        EXPECT_NEAR(v.foot_earth[i][j], l.foot_earth[j], 1e-9) << "leg " << i + 1 << " tick " << k;
      // contact: every supporting foot, and a placing or lifting one inside the 1 mm band
      if (l.sub_phase == leg_state_t::SUB_SUPPORT) {
        EXPECT_TRUE(v.contact[i]) << "leg " << i + 1 << " tick " << k;
      } else {
        EXPECT_EQ(static_cast<bool>(v.contact[i]), l.foot_earth[2] <= 1e-3) << "leg " << i + 1 << " tick " << k;
      }
      if (v.contact[i]) {
        EXPECT_TRUE(std::isfinite(v.touchdown[i][0]));
      } else {
        EXPECT_TRUE(std::isnan(v.touchdown[i][0]));
        EXPECT_EQ(v.slip[i], 0.0);
      }
    }
  }
}

TEST(VehicleNode, LockstepRunWithTheVehicleAcknowledging) {
  const int64_t n = 600;
  Set s({wave(0, 0.5)}, n);
  s.run_to(n);
  ASSERT_TRUE(s.sup->finished());
  EXPECT_FALSE(s.sup->failed());
  expect_healthy(s, n);
  EXPECT_EQ(s.probe.vehicle_acks, n);
  EXPECT_EQ(s.recorder.rows(), n);
  EXPECT_EQ(s.vehicle->last_tick(), n);
  EXPECT_EQ(s.vehicle->published(), n);
  EXPECT_LE(s.vehicle->max_slip(), 1e-6);
  EXPECT_EQ(s.vehicle->silent_leg_ticks(), 0);
  EXPECT_EQ(s.vehicle->counters().malformed, 0);
  EXPECT_EQ(s.vehicle->counters().rejected, 0);
  EXPECT_GT(s.probe.bodies.back().position[0], 2.0);
}

TEST(VehicleNode, WithoutItsAcknowledgementTheLockstepWaits) {
  Set s({wave(0, 0.5)}, 50, /*vehicle_acks=*/false);
  s.sup->start();
  while (s.lcm.handleTimeout(20) > 0) {
  }
  EXPECT_EQ(s.sup->completed(), 0);
  EXPECT_NE(s.sup->waiting_for().find("vehicle"), std::string::npos) << s.sup->waiting_for();
  EXPECT_EQ(s.probe.vehicle.size(), 1u);  // it still publishes VEHICLE_STATE 1
  EXPECT_EQ(s.probe.vehicle_acks, 0);
}

TEST(VehicleNode, ResetReestablishesContacts) {
  Set s({wave(0, 0.5)}, 400);
  s.run_to(200);
  ASSERT_GT(s.probe.bodies.back().position[0], 0.5);
  driver_command_t r{};
  r.utime = wall_clock_us();
  r.seq = 1;
  set_text(r.source, "test");
  r.gait = driver_command_t::GAIT_WAVE;
  r.reset = true;
  publish(s.lcm, "DRIVER_COMMAND", r);
  s.run_to(400);
  ASSERT_TRUE(s.sup->finished());
  EXPECT_EQ(s.vehicle->resets(), 1);
  expect_healthy(s, 400);  // the jump back to the init pose is no slip
}

TEST(VehicleNode, MalformedAndInvalidInputIsCountedAndDropped) {
  const int64_t n = 80;
  Set s({wave(0, 0.5)}, n);
  s.run_to(10);
  const std::vector<uint8_t> junk = {0xde, 0xad, 0xbe, 0xef, 1, 2, 3};
  driver_command_t other{};  // another type's bytes
  std::vector<uint8_t> wrong(other.getEncodedSize());
  other.encode(wrong.data(), 0, static_cast<int>(wrong.size()));
  leg_state_t good = s.probe.legs[4][2];
  std::vector<uint8_t> buf(good.getEncodedSize());
  good.encode(buf.data(), 0, static_cast<int>(buf.size()));
  const std::vector<uint8_t> truncated(buf.begin(), buf.begin() + buf.size() / 2);
  std::vector<uint8_t> oversized = buf;  // a valid message with 1000 bytes too many
  oversized.resize(buf.size() + 1000, 0x7f);
  int sent = 0;
  for (const char* ch : {"LEG_COMMAND", "LEG_STATE_1", "LEG_STATE_2", "LEG_STATE_3", "LEG_STATE_4", "LEG_STATE_5",
                         "LEG_STATE_6", "BODY_STATE"}) {
    for (const std::vector<uint8_t>* b :
         std::initializer_list<const std::vector<uint8_t>*>{&junk, &wrong, &truncated, &oversized}) {
      s.lcm.publish(ch, b->data(), static_cast<unsigned>(b->size()));
      ++sent;
    }
  }
  // decodable but invalid (ticks ahead of the supervisor, which rejects them too): a state on
  // another leg's channel, non-finite joints; an old BODY_STATE again
  const int64_t ahead = s.sup->tick() + 30;
  leg_state_t mislabelled = good;
  mislabelled.tick = ahead;
  mislabelled.leg = 5;
  publish(s.lcm, "LEG_STATE_3", mislabelled);
  leg_state_t nan_joints = good;
  nan_joints.tick = ahead;
  nan_joints.theta = std::nan("");
  publish(s.lcm, "LEG_STATE_3", nan_joints);
  leg_state_t far = good;
  far.tick = ahead + VehicleNode::kMaxAhead + 10;
  publish(s.lcm, "LEG_STATE_3", far);
  publish(s.lcm, "BODY_STATE", s.probe.bodies[3]);
  s.run_to(n);
  ASSERT_TRUE(s.sup->finished());
  EXPECT_EQ(s.vehicle->counters().malformed, sent);
  EXPECT_EQ(s.vehicle->counters().rejected, 4);
  expect_healthy(s, n);
  EXPECT_EQ(s.vehicle->silent_leg_ticks(), 0);
}

TEST(VehicleNode, MakeVehicleStateCarriesEveryField) {
  VehicleModel vm;
  PerLeg<std::optional<JointValues>> q{};
  q[0] = initial_joints(1);
  const VehicleSnapshot s = vm.step(Pose{}, q);
  const vehicle_state_t m = make_vehicle_state(s, 7, 0.07, 123);
  EXPECT_EQ(m.utime, 123);
  EXPECT_EQ(m.tick, 7);
  EXPECT_EQ(m.t, 0.07);
  EXPECT_TRUE(m.controller_alive[0]);
  EXPECT_FALSE(m.controller_alive[1]);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(m.joints[i][0], s.joints[i].d1);
    EXPECT_EQ(m.joints[i][2], s.joints[i].theta);
    EXPECT_EQ(m.foot_earth[i][1], s.foot_earth[i].y());
    EXPECT_TRUE(m.contact[i]);
    EXPECT_EQ(m.touchdown[i][0], s.touchdown[i].x());
    EXPECT_EQ(m.slip[i], 0.0);
  }
  EXPECT_EQ(m.max_slip, 0.0);
}

}  // namespace
}  // namespace asv
