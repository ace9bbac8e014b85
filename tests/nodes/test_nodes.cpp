// The nodes over LCM's memq:// (one process, deterministic): command handling, malformed input,
// and a leg controller restarted mid-run rebuilding its state from LEG_COMMAND's echo.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <vector>

#include "asv/body_state_t.hpp"
#include "asv/driver_command_t.hpp"
#include "asv/event_t.hpp"
#include "probe.hpp"
#include "asv/leg_node.hpp"
#include "asv/messages.hpp"
#include "asv/process.hpp"
#include "asv/recorder_node.hpp"
#include "asv/supervisor_node.hpp"
#include "asv/terrain_node.hpp"

namespace asv {
namespace {

using testing::Probe;

struct Set {
  explicit Set(std::vector<ScenarioCommand> commands, int64_t ticks = 200, Gait gait = Gait::Wave,
               int64_t min_tick_period_us = 0)
      : lcm("memq://"), probe(lcm), recorder(lcm, RecorderOptions{}) {
    for (int leg = 1; leg <= 6; ++leg) legs.push_back(std::make_unique<LegNode>(lcm, leg));
    SupervisorOptions o;
    o.gait = gait;
    o.commands = std::move(commands);
    o.run_ticks = ticks;
    o.min_tick_period_us = min_tick_period_us;
    sup = std::make_unique<SupervisorNode>(lcm, o);
  }
  // handle messages until the supervisor has completed `tick` (or finished)
  void run_to(int64_t tick) {
    if (!sup->finished() && sup->tick() == 0) sup->start();
    // (no draining afterwards: in lockstep every handled message leads to the next tick)
    while (!sup->finished() && sup->completed() < tick) ASSERT_GT(lcm.handleTimeout(1000), 0) << sup->waiting_for();
  }
  lcm::LCM lcm;
  Probe probe;
  RecorderNode recorder;
  std::vector<std::unique_ptr<LegNode>> legs;
  std::unique_ptr<SupervisorNode> sup;
};

ScenarioCommand wave(double t, double vx, double vy, double wz, int index = 0) {
  DriverInput in;
  in.gait = Gait::Wave;
  in.vx = vx, in.vy = vy, in.wz = wz;
  return ScenarioCommand{t, in, index};
}

driver_command_t live(double vx, double vy, double wz, int8_t gait = driver_command_t::GAIT_WAVE) {
  driver_command_t c{};
  c.utime = wall_clock_us();
  c.seq = 1;
  set_text(c.source, "test");
  c.gait = gait;
  c.vx = vx, c.vy = vy, c.wz = wz;
  return c;
}

TEST(SupervisorNode, LockstepRunCompletesEveryTickInOrder) {
  Set s({wave(0, 0.5, 0, 0)}, 150);
  s.run_to(150);
  ASSERT_TRUE(s.sup->finished());
  ASSERT_EQ(s.probe.bodies.size(), 150u);
  for (std::size_t i = 0; i < s.probe.bodies.size(); ++i)
    EXPECT_EQ(s.probe.bodies[i].tick, static_cast<int64_t>(i + 1));
  EXPECT_EQ(s.probe.legs.size(), 6u * 150u);
  EXPECT_EQ(s.recorder.rows(), 150);
  EXPECT_EQ(s.probe.bodies.back().input_source, body_state_t::SOURCE_SCENARIO);
  EXPECT_EQ(s.probe.bodies.back().mode, body_state_t::MODE_WALKING);
  EXPECT_NEAR(s.probe.bodies.back().input_vx, 0.5, 0.0);
}

TEST(SupervisorNode, PacedLockstepSpacesTheTicksAndKeepsTheirContent) {
  // --max-tick-rate: a tick begins no sooner than the period after the previous one began; what the
  // ticks carry is the unpaced run's
  Set fast({wave(0, 0.5, 0, 0.1)}, 30);
  fast.run_to(30);
  constexpr int64_t kPeriod = 20000;
  Set paced({wave(0, 0.5, 0, 0.1)}, 30, Gait::Wave, kPeriod);
  paced.sup->start();
  const int64_t t0 = monotonic_us();
  std::vector<int64_t> begun;
  int64_t seen = 0;
  while (!paced.sup->finished() && monotonic_us() - t0 < 10000000) {
    const int64_t w = paced.sup->wakeup();
    const int64_t now = monotonic_us();
    paced.lcm.handleTimeout(static_cast<int>(std::clamp<int64_t>(w > now ? (w - now) / 1000 + 1 : 1, 1, 100)));
    paced.sup->poll(monotonic_us());
    if (paced.sup->tick() > seen) seen = paced.sup->tick(), begun.push_back(monotonic_us());
  }
  ASSERT_TRUE(paced.sup->finished());
  ASSERT_EQ(paced.probe.bodies.size(), fast.probe.bodies.size());
  for (std::size_t i = 0; i < fast.probe.bodies.size(); ++i) {
    const body_state_t &a = fast.probe.bodies[i], &b = paced.probe.bodies[i];
    EXPECT_EQ(a.tick, b.tick);
    EXPECT_EQ(a.position[0], b.position[0]) << "tick " << a.tick;
    EXPECT_EQ(a.euler[2], b.euler[2]) << "tick " << a.tick;
  }
  ASSERT_EQ(begun.size(), 30u);
  for (std::size_t i = 1; i < begun.size(); ++i) EXPECT_GE(begun[i] - begun[i - 1], kPeriod - 1000) << "tick " << i + 1;
}

TEST(SupervisorNode, LiveDriverCommandTakesOverFromScenario) {
  Set s({wave(0, 0.5, 0, 0)}, 300);
  s.run_to(100);
  publish(s.lcm, "DRIVER_COMMAND", live(0.0, 0.2, 0.0));
  s.run_to(300);
  const body_state_t& b = s.probe.bodies.back();
  EXPECT_EQ(b.input_source, body_state_t::SOURCE_LIVE);
  EXPECT_DOUBLE_EQ(b.input_vx, 0.0);
  EXPECT_DOUBLE_EQ(b.input_vy, 0.2);
  EXPECT_DOUBLE_EQ(b.ordered_rates[1], 0.2);
  EXPECT_GT(b.rates[1], 0.15);  // the lateral filter (tau 0.5 s) has mostly followed after 2 s
  EXPECT_LT(std::abs(b.rates[0]), 0.01);
  EXPECT_EQ(s.probe.count(event_t::KIND_COMMAND_TAKEOVER), 1);
}

TEST(SupervisorNode, NonFiniteCommandRejectedWithEvent) {
  Set s({wave(0, 0.5, 0, 0)}, 50);
  s.run_to(10);
  publish(s.lcm, "DRIVER_COMMAND", live(std::nan(""), 0.0, 0.0));
  publish(s.lcm, "DRIVER_COMMAND", live(0.0, INFINITY, 0.0));
  s.run_to(50);
  EXPECT_EQ(s.probe.count(event_t::KIND_COMMAND_REJECTED), 2);
  EXPECT_EQ(s.sup->rejected_commands(), 2);
  EXPECT_EQ(s.probe.bodies.back().input_source, body_state_t::SOURCE_SCENARIO);  // the scenario goes on
  EXPECT_EQ(s.probe.bodies.back().rejected_commands, 2);
}

TEST(SupervisorNode, GaitSwitchOnlyWithReset) {
  Set s({wave(0, 0.3, 0, 0)}, 100);
  s.run_to(10);
  driver_command_t ftl = live(0, 0, 0, driver_command_t::GAIT_FTL);
  ftl.speed = 0.5;
  publish(s.lcm, "DRIVER_COMMAND", ftl);
  s.run_to(20);
  EXPECT_EQ(s.probe.count(event_t::KIND_COMMAND_REJECTED), 1);
  EXPECT_EQ(s.probe.bodies.back().gait, driver_command_t::GAIT_WAVE);
  ftl.reset = true;
  publish(s.lcm, "DRIVER_COMMAND", ftl);
  s.run_to(30);
  EXPECT_EQ(s.probe.count(event_t::KIND_RESET), 1);
  EXPECT_EQ(s.probe.bodies.back().gait, driver_command_t::GAIT_FTL);
  EXPECT_NEAR(s.probe.bodies.back().position[0], 0.0, 1e-3);  // init.c: back at the origin, at rest
}

TEST(SupervisorNode, OutOfRangeCommandClampedWithEvent) {
  Set s({wave(0, 0, 0, 0)}, 40);
  s.run_to(5);
  publish(s.lcm, "DRIVER_COMMAND", live(5.0, -3.0, 0.5));
  s.run_to(40);
  const body_state_t& b = s.probe.bodies.back();
  EXPECT_DOUBLE_EQ(b.input_vx, 2.0);
  EXPECT_DOUBLE_EQ(b.input_vy, -1.0);
  EXPECT_DOUBLE_EQ(b.input_wz, 0.5);
  EXPECT_TRUE(b.warnings & body_state_t::WARN_CLAMPED);
  EXPECT_EQ(b.clamped_commands, 1);
  ASSERT_EQ(s.probe.count(event_t::KIND_COMMAND_CLAMPED), 1);
}

TEST(SupervisorNode, RepeatedCommandIsOneCommand) {
  // a console repeats its whole input at 20 Hz: one clamp, one stop event, not one per repeat
  Set s({wave(0, 0, 0, 0)}, 60);
  s.run_to(5);
  for (int i = 0; i < 10; ++i) {
    driver_command_t c = live(3.0, 0, 0);
    c.seq = 1 + i;
    publish(s.lcm, "DRIVER_COMMAND", c);
  }
  s.run_to(20);
  for (int i = 0; i < 10; ++i) {
    driver_command_t c = live(0, 0, 0);
    c.stop = true;
    c.seq = 11 + i;
    publish(s.lcm, "DRIVER_COMMAND", c);
  }
  s.run_to(60);
  EXPECT_EQ(s.probe.count(event_t::KIND_COMMAND_CLAMPED), 1);
  EXPECT_EQ(s.probe.count(event_t::KIND_STOP), 1);
  EXPECT_EQ(s.probe.bodies.back().clamped_commands, 1);
  EXPECT_EQ(s.probe.bodies.back().input_seq, 20);
  EXPECT_TRUE(s.probe.bodies.back().input_stop);
}

TEST(Nodes, MalformedPayloadsAreCountedAndDropped) {
  Set s({wave(0, 0.5, 0, 0)}, 60);
  s.run_to(10);
  const std::vector<uint8_t> junk = {0xde, 0xad, 0xbe, 0xef, 1, 2, 3};
  // a valid message truncated, and one with the wrong fingerprint (another type's bytes)
  driver_command_t good = live(0.1, 0, 0);
  std::vector<uint8_t> buf(good.getEncodedSize());
  good.encode(buf.data(), 0, static_cast<int>(buf.size()));
  const std::vector<uint8_t> truncated(buf.begin(), buf.begin() + buf.size() / 2);
  for (const char* ch : {"DRIVER_COMMAND", "LEG_STATE_3", "TICK_ACK", "LEG_COMMAND", "BODY_STATE"}) {
    s.lcm.publish(ch, junk.data(), static_cast<unsigned>(junk.size()));
    s.lcm.publish(ch, truncated.data(), static_cast<unsigned>(truncated.size()));
  }
  s.lcm.publish("LEG_STATE_2", buf.data(), static_cast<unsigned>(buf.size()));  // wrong type on the channel
  s.run_to(60);
  EXPECT_TRUE(s.sup->finished());
  // supervisor: DRIVER_COMMAND, LEG_STATE_3, TICK_ACK (2 each) + the wrong type on LEG_STATE_2
  EXPECT_EQ(s.sup->counters().malformed, 7);
  EXPECT_EQ(s.legs[0]->counters().malformed, 2);  // LEG_COMMAND
  EXPECT_EQ(s.recorder.counters().malformed, 7);  // BODY_STATE, LEG_STATE_3, LEG_STATE_2, LEG_COMMAND (held)
  EXPECT_EQ(s.recorder.rows(), 60);
}

TEST(Nodes, RestartedLegRebuildsFromEchoAndContinuesIdentically) {
  // reference run
  std::vector<leg_state_t> ref;
  {
    Set s({wave(0, 0.5, 0, 0.05)}, 400);
    s.run_to(400);
    for (const auto& l : s.probe.legs)
      if (l.leg == 3) ref.push_back(l);
  }
  // the same run, with leg 3's controller replaced by a fresh one after tick 173
  Set s({wave(0, 0.5, 0, 0.05)}, 400);
  s.run_to(173);
  s.legs[2] = std::make_unique<LegNode>(s.lcm, 3);
  s.sup->start();
  s.run_to(400);
  std::vector<leg_state_t> got;
  for (const auto& l : s.probe.legs)
    if (l.leg == 3) got.push_back(l);
  ASSERT_EQ(got.size(), ref.size());
  for (std::size_t i = 0; i < ref.size(); ++i) {
    ASSERT_EQ(got[i].tick, ref[i].tick);
    EXPECT_EQ(got[i].sub_phase, ref[i].sub_phase) << "tick " << ref[i].tick;
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(got[i].foot_earth[j], ref[i].foot_earth[j], 1e-12) << "tick " << ref[i].tick;
      EXPECT_NEAR(got[i].foothold[j], ref[i].foothold[j], 1e-12) << "tick " << ref[i].tick;
    }
  }
}

}  // namespace
}  // namespace asv
