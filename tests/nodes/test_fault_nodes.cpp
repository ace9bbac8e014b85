// Fault handling of the nodes over memq:// (docs/fault_tolerance.md): a leg controller that hears
// no LEG_COMMAND holds by itself; FAULT_INJECT is obeyed only with allow_fault_injection; the
// supervisor refuses motion while a leg is faulty and accepts stop.
#include <gtest/gtest.h>

#include <cmath>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <vector>

#include "asv/body_state_t.hpp"
#include "asv/event_t.hpp"
#include "probe.hpp"
#include "asv/fault_inject_t.hpp"
#include "asv/leg_node.hpp"
#include "asv/messages.hpp"
#include "asv/supervisor_node.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {
namespace {

using testing::Probe;

void drain(lcm::LCM& lcm) {
  while (lcm.handleTimeout(0) > 0) {
  }
}

// One LEG_COMMAND of a walking supervisor with leg 1 in the air (transfer).
leg_command_t command_with_leg1_in_the_air(WalkSupervisor& sup, std::vector<LegController>& ctl) {
  DriverInput in;
  in.kind = DriverInput::Kind::Motion;
  in.vx = 0.5;
  for (int k = 0; k < 3000; ++k) {
    const SupervisorTick t = sup.step(in);
    for (int leg = 1; leg <= 6; ++leg)
      sup.update_leg(leg, ctl[leg - 1].step(leg_tick_command(t, sup, leg)).state, t.tick);
    if (k > 300 && sup.leg(1).state.sub == SubPhase::Transfer) return make_leg_command(t, sup, 1);
  }
  ADD_FAILURE() << "leg 1 never in transfer";
  return {};
}

TEST(LegNodeFaults, HoldsOnSilenceAndPlacesAFootInTheAirStraightDown) {
  lcm::LCM lcm("memq://");
  Probe probe(lcm);
  int64_t now = 0;
  LegNodeOptions o;
  o.stale_us = 0;
  LegNode node(lcm, 1, o, wall_clock_us, [&] { return now; });
  WalkSupervisor sup(WalkConfig{}, Gait::Wave);
  std::vector<LegController> ctl;
  for (int leg = 1; leg <= 6; ++leg) ctl.emplace_back(leg);
  const leg_command_t cmd = command_with_leg1_in_the_air(sup, ctl);
  publish(lcm, "LEG_COMMAND", cmd);
  drain(lcm);
  ASSERT_EQ(probe.legs.size(), 1u);
  EXPECT_EQ(probe.legs[0].mode, leg_state_t::MODE_WALKING);
  const double z0 = probe.legs[0].foot_earth[2];
  ASSERT_GT(z0, 0.1);
  // 240 ms: nothing yet (hold after max(2 ticks, 250 ms))
  now = 240000;
  node.poll(now);
  drain(lcm);
  EXPECT_FALSE(node.holding());
  now = 251000;
  node.poll(now);
  drain(lcm);
  ASSERT_TRUE(node.holding());
  EXPECT_EQ(node.heartbeat_state(), heartbeat_t::STATE_HOLDING);
  EXPECT_EQ(probe.count(event_t::KIND_LEG_HOLDING), 1);
  // it ticks on by itself until the foot stands
  for (int k = 0; k < 200; ++k) {
    now += 10000;
    node.poll(now);
    drain(lcm);
  }
  const leg_state_t& last = probe.legs.back();
  EXPECT_EQ(last.mode, leg_state_t::MODE_HOLDING);
  EXPECT_EQ(last.sub_phase, leg_state_t::SUB_SUPPORT);
  EXPECT_EQ(last.tick, cmd.tick);  // no new tick without the supervisor
  EXPECT_NEAR(last.foot_earth[2], 0.0, 1e-12);
  EXPECT_NEAR(last.foot_earth[0], probe.legs[0].foot_earth[0], 1e-12);  // straight down
  EXPECT_NEAR(last.foot_earth[1], probe.legs[0].foot_earth[1], 1e-12);
}

TEST(LegNodeFaults, FaultInjectIsIgnoredWithoutPermission) {
  lcm::LCM lcm("memq://");
  Probe probe(lcm);
  LegNode node(lcm, 2);
  fault_inject_t f{};
  f.leg = 2;
  f.kind = fault_inject_t::KIND_GARBLE;
  publish(lcm, "FAULT_INJECT", f);
  drain(lcm);
  EXPECT_EQ(node.counters().rejected, 1);
  ASSERT_EQ(probe.count(event_t::KIND_FAULT_INJECTED), 1);
  EXPECT_NE(get_text(probe.events.back().text).find("--allow-fault-injection"), std::string::npos);
}

TEST(LegNodeFaults, DropIsSeededAndDeterministic) {
  auto run = [](int64_t seed) {
    lcm::LCM lcm("memq://");
    Probe probe(lcm);
    LegNodeOptions o;
    o.allow_fault_injection = true;
    LegNode node(lcm, 3, o);
    fault_inject_t f{};
    f.leg = 3;
    f.kind = fault_inject_t::KIND_DROP;
    f.fraction = 0.3;
    f.seed = seed;
    publish(lcm, "FAULT_INJECT", f);
    drain(lcm);
    WalkSupervisor sup(WalkConfig{}, Gait::Wave);
    DriverInput in;
    for (int k = 0; k < 1000; ++k) {
      publish(lcm, "LEG_COMMAND", make_leg_command(sup.step(in), sup, wall_clock_us()));
      drain(lcm);
    }
    std::vector<int64_t> ticks;
    for (const auto& l : probe.legs) ticks.push_back(l.tick);
    EXPECT_EQ(static_cast<int64_t>(ticks.size()) + node.dropped(), 1000);
    return ticks;
  };
  const auto a = run(7), b = run(7), c = run(8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_NEAR(a.size() / 1000.0, 0.7, 0.05);
}

ScenarioCommand wave(double t, double vx) {
  DriverInput in;
  in.gait = Gait::Wave;
  in.vx = vx;
  return ScenarioCommand{t, in, 0};
}

TEST(SupervisorFaults, MissedStatesMakeALegFaultyAndMotionIsRefused) {
  lcm::LCM lcm("memq://");
  Probe probe(lcm);
  std::vector<std::unique_ptr<LegNode>> legs;
  for (int leg = 1; leg <= 6; ++leg) legs.push_back(std::make_unique<LegNode>(lcm, leg));
  SupervisorOptions o;
  o.commands = {wave(0.0, 0.5)};
  o.run_ticks = 2000;
  o.ack_nodes = {};
  o.external_clock = true;
  SupervisorNode sup(lcm, o);
  sup.start();
  auto tick = [&] {
    drain(lcm);
    if (!sup.tick_complete()) sup.boundary();
    drain(lcm);
    ASSERT_TRUE(sup.tick_complete()) << sup.waiting_for();
    sup.next_tick();
  };
  for (int k = 0; k < 300; ++k) tick();
  EXPECT_EQ(sup.faulty_mask(), 0);
  legs[3].reset();  // leg 4 dies
  tick();
  EXPECT_EQ(sup.faulty_mask(), 0);  // one miss
  tick();
  EXPECT_EQ(sup.faulty_mask(), 1 << 3);  // the second consecutive miss
  ASSERT_EQ(probe.count(event_t::KIND_LEG_FAULT), 1);
  EXPECT_EQ(probe.bodies.back().faulty_legs, 1 << 3);
  EXPECT_EQ(probe.bodies.back().mode, body_state_t::MODE_FAULT);
  // a live command to walk is refused, a stop is accepted
  driver_command_t c{};
  c.gait = driver_command_t::GAIT_WAVE;
  c.vx = 0.3;
  c.seq = 1;
  publish(lcm, "DRIVER_COMMAND", c);
  tick();
  EXPECT_EQ(sup.rejected_commands(), 1);
  c.stop = true;
  c.seq = 2;
  publish(lcm, "DRIVER_COMMAND", c);
  tick();
  EXPECT_EQ(sup.rejected_commands(), 1);
  EXPECT_EQ(probe.count(event_t::KIND_STOP), 1);
  for (int k = 0; k < 300; ++k) tick();
  EXPECT_EQ(probe.count(event_t::KIND_SAFE_STOP), 1);
  EXPECT_EQ(probe.bodies.back().mode, body_state_t::MODE_SAFE_STOP);
  // every LEG_COMMAND orders a hold now: the five live legs report ready in support
  for (int leg : {1, 2, 3, 5, 6}) {
    const leg_state_t* last = nullptr;
    for (const auto& l : probe.legs)
      if (l.leg == leg) last = &l;
    ASSERT_NE(last, nullptr);
    EXPECT_EQ(last->mode, leg_state_t::MODE_READY) << leg;
  }
  // restarted: rebuilt from the echo, ready after 100 ms, then a motion command resumes
  legs[3] = std::make_unique<LegNode>(lcm, 4);
  int k_ready = 0;
  while (sup.faulty_mask() != 0 && k_ready < 100) tick(), ++k_ready;
  EXPECT_EQ(sup.faulty_mask(), 0);
  EXPECT_GE(k_ready, 10);  // 100 ms of in-time states in support
  EXPECT_LE(k_ready, 60);
  EXPECT_EQ(probe.count(event_t::KIND_LEG_RECOVERED), 2);  // the leg, then "every leg is ready"
  EXPECT_EQ(probe.count(event_t::KIND_WALKING_RESUMED), 0);
  c.stop = false;
  c.seq = 3;
  publish(lcm, "DRIVER_COMMAND", c);
  tick();
  EXPECT_EQ(probe.count(event_t::KIND_WALKING_RESUMED), 1);
  for (int k = 0; k < 200; ++k) tick();
  EXPECT_GT(probe.bodies.back().rates[0], 0.2);
  EXPECT_EQ(probe.bodies.back().mode, body_state_t::MODE_WALKING);
}

TEST(SupervisorFaults, ALegReportingModeFaultyIsFaultyAtOnceAndDoesNotRecoverWhileItDoes) {
  lcm::LCM lcm("memq://");
  Probe probe(lcm);
  std::vector<std::unique_ptr<LegNode>> legs;
  for (int leg = 1; leg <= 6; ++leg) legs.push_back(std::make_unique<LegNode>(lcm, leg));
  SupervisorOptions o;
  o.commands = {wave(0.0, 0.5)};
  o.run_ticks = 2000;
  o.ack_nodes = {};
  o.external_clock = true;
  SupervisorNode sup(lcm, o);
  sup.start();
  auto tick = [&] {
    drain(lcm);
    if (!sup.tick_complete()) sup.boundary();
    drain(lcm);
    ASSERT_TRUE(sup.tick_complete()) << sup.waiting_for();
    sup.next_tick();
  };
  for (int k = 0; k < 200; ++k) tick();
  drain(lcm);  // the states of tick 201
  // leg 4's controller is replaced by one that reports itself faulty (an actuator fault): its
  // last real state, now with mode FAULTY, on time every tick
  legs[3].reset();
  leg_state_t me{};
  for (const auto& l : probe.legs)
    if (l.leg == 4) me = l;
  ASSERT_EQ(me.tick, sup.tick());
  me.mode = leg_state_t::MODE_FAULTY;
  const double dt = me.t / static_cast<double>(me.tick);
  auto speak = [&] {
    me.tick = sup.tick();
    me.t = static_cast<double>(me.tick) * dt;  // t = k dt, as every leg sends it (docs/security.md)
    publish(lcm, leg_state_channel(4), me);
  };
  sup.next_tick();  // not complete yet: leg 4's state of this tick is the faulty one below
  speak();
  drain(lcm);
  EXPECT_EQ(sup.faulty_mask(), 1 << 3);
  ASSERT_EQ(probe.count(event_t::KIND_LEG_FAULT), 1);
  const event_t* fault = nullptr;
  for (const auto& e : probe.events)
    if (e.kind == event_t::KIND_LEG_FAULT) fault = &e;
  EXPECT_EQ(fault->leg, 4);
  EXPECT_NE(get_text(fault->text).find("leg 4 faulty: the leg reports itself faulty (mode FAULTY)"), std::string::npos)
      << get_text(fault->text);
  EXPECT_EQ(fault->tick, sup.tick());
  // its states are used (they answer the tick), but never count for recovery
  EXPECT_TRUE(sup.detector().leg(4).in);
  EXPECT_TRUE(sup.tick_complete());
  tick();
  EXPECT_EQ(probe.bodies.back().faulty_legs, 1 << 3);
  for (int k = 0; k < 300; ++k) {
    speak();
    tick();
  }
  EXPECT_EQ(sup.faulty_mask(), 1 << 3);
  EXPECT_EQ(probe.count(event_t::KIND_LEG_FAULT), 1);
  EXPECT_EQ(probe.count(event_t::KIND_LEG_RECOVERED), 0);
  EXPECT_EQ(probe.count(event_t::KIND_SAFE_STOP), 1);
  // a controller that does not report itself faulty (rebuilt from the echo) recovers
  legs[3] = std::make_unique<LegNode>(lcm, 4);
  int k_ready = 0;
  while (sup.faulty_mask() != 0 && k_ready < 100) tick(), ++k_ready;
  EXPECT_EQ(sup.faulty_mask(), 0);
  EXPECT_GE(k_ready, 10);
  EXPECT_EQ(probe.count(event_t::KIND_LEG_RECOVERED), 2);  // the leg, then "every leg is ready"
}

}  // namespace
}  // namespace asv
