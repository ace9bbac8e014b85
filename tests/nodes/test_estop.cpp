// The supervisor's ESTOP on the leg bus (docs/legbus.md "ESTOP"), with every node of asv_sim on the inproc bus in
// simulated time: a leg controller that keeps driving its actuators against the containment (its setpoints carry
// no hold bit) makes the supervisor send NMT "stop all nodes"; every actuator board stops and holds, an EVENT names
// it; the operator's reset releases it (NMT start all nodes), the legs recover and a motion command walks again.
// Also: an ESTOP sent by another node is heard and reported, and healthy faults (a kill) need no ESTOP.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <vector>

#include "asv/body_state_t.hpp"
#include "asv/event_t.hpp"
#include "asv/leg_bus_engine.hpp"
#include "asv/leg_node.hpp"
#include "asv/legbus/canopen.hpp"
#include "asv/legbus/codec.hpp"
#include "asv/legbus/e2e.hpp"
#include "asv/recorder_node.hpp"
#include "asv/supervisor_node.hpp"
#include "asv/terrain_node.hpp"
#include "asv/transport.hpp"
#include "asv/vehicle_node.hpp"

namespace asv {
namespace {

using legbus::NmtState;

ScenarioCommand walk_at(double t, int index) {
  ScenarioCommand c;
  c.t = t;
  c.index = index;
  c.input.kind = DriverInput::Kind::Motion;
  c.input.gait = Gait::Wave;
  c.input.vx = 0.5;
  return c;
}

ScenarioCommand reset_at(double t, int index) {
  ScenarioCommand c;
  c.t = t;
  c.index = index;
  c.input.kind = DriverInput::Kind::Reset;
  c.input.gait = Gait::Wave;
  return c;
}

// asv_sim's engine (sim/asv_sim.cpp) with the leg bus, and a hook between ticks.
struct Engine {
  static constexpr double kDt = 0.01;
  InprocTransport lcm;
  int64_t now_us = 0;
  std::function<int64_t()> clock = [this] { return now_us; };
  MessageCounters counters;
  Subscriptions subs{lcm, counters};
  std::vector<event_t> events;
  std::vector<body_state_t> bodies;
  leg_state_t last_state[kNumLegs]{};
  RecorderNode recorder{lcm, RecorderOptions{}, clock};
  TerrainNode terrain{lcm, clock};
  VehicleNode vehicle{lcm, {}, clock};
  std::vector<std::unique_ptr<LegNode>> legs;
  std::unique_ptr<SupervisorNode> supervisor;
  std::unique_ptr<SimLegBus> bus;

  explicit Engine(std::vector<ScenarioCommand> commands, int64_t ticks) {
    subs.on<event_t>("EVENT", [this](const event_t& e, const std::string&) { events.push_back(e); });
    subs.on<body_state_t>("BODY_STATE", [this](const body_state_t& b, const std::string&) { bodies.push_back(b); });
    subs.on<leg_state_t>("LEG_STATE_[1-6]", [this](const leg_state_t& l, const std::string&) {
      if (l.leg >= 1 && l.leg <= kNumLegs) last_state[l.leg - 1] = l;
    });
    for (int leg = 1; leg <= kNumLegs; ++leg) legs.push_back(make_leg(leg));
    SupervisorOptions so;
    so.walk.dt = kDt;
    so.commands = std::move(commands);
    so.run_ticks = ticks;
    so.ack_nodes = {"recorder", "vehicle"};
    so.external_clock = true;
    supervisor = std::make_unique<SupervisorNode>(lcm, so, clock);
    SimLegBusOptions bo;
    bo.dt = kDt;
    bus = std::make_unique<SimLegBus>(bo, lcm);
    bus->attach_vehicle(vehicle);
    for (auto& l : legs) bus->attach_leg(*l);
    bus->attach_supervisor(*supervisor);
  }
  std::unique_ptr<LegNode> make_leg(int leg) {
    LegNodeOptions lo;
    lo.stale_us = 0;
    return std::make_unique<LegNode>(lcm, leg, lo, clock, clock);
  }
  std::vector<LegNode*> leg_ptrs() {
    std::vector<LegNode*> v;
    for (auto& l : legs) v.push_back(l.get());
    return v;
  }
  void kill(int leg) {
    bus->detach_leg(leg);
    legs[leg - 1].reset();
  }
  void restart(int leg) {
    legs[leg - 1] = make_leg(leg);
    bus->attach_leg(*legs[leg - 1]);
  }
  // Runs the scenario; `between(k)` after tick k is complete, `at_start(k)` once tick k's clock has started.
  void run(const std::function<void(int64_t)>& between, const std::function<void(int64_t)>& at_start) {
    auto drain = [this]() -> int { return lcm.dispatch_all(); };
    terrain.publish_now();
    bus->power_up(drain);
    bus->begin_tick(1, 0, leg_ptrs());
    at_start(1);
    supervisor->start();
    while (!supervisor->finished()) {
      drain();
      bus->settle(drain, leg_ptrs());
      const int64_t k = supervisor->tick();
      now_us = std::llround(k * kDt * 1e6) - 1;
      for (auto& l : legs)
        if (l) l->poll(now_us);
      drain();
      if (!supervisor->tick_complete()) {
        supervisor->boundary();
        drain();
      }
      ASSERT_TRUE(supervisor->tick_complete()) << "tick " << k << ": " << supervisor->waiting_for();
      between(k);
      drain();
      now_us = std::llround(k * kDt * 1e6);
      bus->begin_tick(k + 1, now_us, leg_ptrs());
      at_start(k + 1);
      supervisor->next_tick();
    }
    lcm.dispatch_all();
  }
  std::vector<const event_t*> of_kind(int16_t kind) const {
    std::vector<const event_t*> v;
    for (const auto& e : events)
      if (e.kind == kind) v.push_back(&e);
    return v;
  }
};

TEST(SupervisorEstop, ALegDrivenAgainstTheContainmentIsStoppedByTheEstopAndTheResetReleasesIt) {
  // walk; leg 3's controller dies at tick 150 but a rogue node keeps sending its setpoints without the hold bit
  // (and moving d2); it stops at tick 260 and leg 3's controller is restarted; the operator resets at 3 s and
  // orders walking at 4.5 s
  Engine e({walk_at(0.0, 0), reset_at(3.0, 1), walk_at(4.5, 2)}, 700);
  auto rogue = e.bus->attach(0, "rogue");
  legbus::ClampCounts clamps;
  JointValues q;
  int64_t rogue_from = 0, rogue_until = 260, estop_tick = 0, released_tick = 0;
  JointValues held[kNumLegs];
  bool all_stopped = false;
  e.run(
      [&](int64_t k) {
        if (k == 150) {
          const leg_state_t& s = e.last_state[2];
          q = JointValues{s.d1, s.d2, s.theta};
          e.kill(3);
          rogue_from = 151;
        }
        if (k == rogue_until) e.restart(3);
        if (!estop_tick && e.supervisor->estop_standing()) estop_tick = k;
        if (estop_tick && k == estop_tick + 2) {  // the ESTOP went out in tick estop_tick: every board stopped
          all_stopped = true;
          for (int leg = 1; leg <= kNumLegs; ++leg) {
            all_stopped = all_stopped && e.vehicle.board(leg)->state() == NmtState::kStopped;
            held[leg - 1] = e.vehicle.board(leg)->position();
          }
        }
        if (estop_tick && k == 295)  // still held, although the rogue went on moving d2 until tick 260
          for (int leg = 1; leg <= kNumLegs; ++leg) {
            EXPECT_EQ(e.vehicle.board(leg)->state(), NmtState::kStopped) << "leg " << leg;
            EXPECT_EQ(e.vehicle.board(leg)->position().d1, held[leg - 1].d1) << "leg " << leg;
            EXPECT_EQ(e.vehicle.board(leg)->position().d2, held[leg - 1].d2) << "leg " << leg;
            EXPECT_EQ(e.vehicle.board(leg)->position().theta, held[leg - 1].theta) << "leg " << leg;
          }
        if (!released_tick && estop_tick && !e.supervisor->estop_standing()) released_tick = k;
      },
      [&](int64_t k) {
        if (!rogue_from || k < rogue_from || k >= rogue_until) return;
        q.d2 += 1e-3;  // it drives the leg
        legbus::Setpoint sp;
        sp.d1 = q.d1, sp.d2 = q.d2, sp.theta = q.theta;
        sp.hold = false;
        legbus::CanFrame f;
        legbus::encode_setpoint(3, sp, legbus::e2e::tick_tag(k), f, clamps);
        rogue->send(f);
      });

  // leg 3 faulty at its second missed state (tick 152), the containment's hold order from tick 153, two ticks of
  // unheld setpoints (153, 154): the ESTOP in tick 154
  const auto faults = e.of_kind(event_t::KIND_LEG_FAULT);
  ASSERT_FALSE(faults.empty());
  EXPECT_EQ(faults[0]->leg, 3);
  EXPECT_EQ(faults[0]->tick, 152);
  EXPECT_EQ(estop_tick, 154);
  const auto estops = e.of_kind(event_t::KIND_ESTOP);
  ASSERT_EQ(estops.size(), 2u);  // sent, released
  EXPECT_EQ(estops[0]->leg, 3);
  EXPECT_EQ(estops[0]->severity, event_t::SEV_ERROR);
  EXPECT_NE(get_text(estops[0]->text).find("NMT stop all nodes on bus shared"), std::string::npos);
  EXPECT_NE(get_text(estops[0]->text).find("leg 3's setpoints carry no hold bit"), std::string::npos);
  EXPECT_TRUE(all_stopped);
  // the other five controllers lose their feedback: actuator faults, every leg faulty until the release
  int actuator_faults = 0;
  for (const event_t* a : e.of_kind(event_t::KIND_ACTUATOR_FAULT))
    actuator_faults += a->severity == event_t::SEV_ERROR && a->tick == estop_tick + 2;
  EXPECT_EQ(actuator_faults, 5);
  EXPECT_EQ(e.supervisor->estops_sent(), 1);
  // released by the reset of tick 301 (t = 3.0 s is the command of tick 301)
  EXPECT_EQ(released_tick, 301);
  EXPECT_EQ(estops[1]->severity, event_t::SEV_INFO);
  EXPECT_NE(get_text(estops[1]->text).find("ESTOP released: NMT start all nodes"), std::string::npos);
  // every board operational again, no leg faulty at the end, and walking resumed after 4.5 s
  for (int leg = 1; leg <= kNumLegs; ++leg)
    EXPECT_EQ(e.vehicle.board(leg)->state(), NmtState::kOperational) << "leg " << leg;
  EXPECT_TRUE(e.supervisor->unrecovered().empty()) << e.supervisor->unrecovered();
  EXPECT_EQ(e.of_kind(event_t::KIND_WALKING_RESUMED).size(), 1u);
  ASSERT_EQ(e.bodies.size(), 700u);
  EXPECT_EQ(e.bodies.back().faulty_legs, 0);
  EXPECT_EQ(e.bodies.back().mode, body_state_t::MODE_WALKING);
  EXPECT_GT(e.bodies.back().position[0] - e.bodies[460].position[0], 0.5 * 1.5);  // 0.5 m/s for the last 2.4 s
}

TEST(SupervisorEstop, AKilledControllerNeedsNoEstopItsBoardHoldsByItsWatchdog) {
  Engine e({walk_at(0.0, 0)}, 300);
  e.run(
      [&](int64_t k) {
        if (k == 150) e.kill(3);
        if (k == 200) e.restart(3);
      },
      [](int64_t) {});
  EXPECT_TRUE(e.of_kind(event_t::KIND_ESTOP).empty());
  EXPECT_FALSE(e.supervisor->estop_standing());
  EXPECT_EQ(e.of_kind(event_t::KIND_LEG_FAULT).size(), 1u);
  EXPECT_EQ(e.vehicle.board(3)->state(), NmtState::kOperational);
}

TEST(SupervisorEstop, AnEstopFromAnotherNodeIsHeardAndStandsUntilTheReset) {
  Engine e({walk_at(0.0, 0), reset_at(2.0, 1)}, 260);
  auto console = e.bus->attach(0, "console");
  e.run([](int64_t) {},
        [&](int64_t k) {
          if (k == 100) console->send(legbus::make_estop());
        });
  const auto estops = e.of_kind(event_t::KIND_ESTOP);
  ASSERT_EQ(estops.size(), 2u);
  EXPECT_NE(get_text(estops[0]->text).find("ESTOP heard on bus shared"), std::string::npos);
  EXPECT_EQ(estops[0]->tick, 100);
  EXPECT_NE(get_text(estops[1]->text).find("ESTOP released"), std::string::npos);
  EXPECT_EQ(estops[1]->tick, 200);            // accepted before tick 201's step, as its KIND_RESET
  EXPECT_EQ(e.supervisor->estops_sent(), 0);  // heard, not sent
  for (int leg = 1; leg <= kNumLegs; ++leg) EXPECT_EQ(e.vehicle.board(leg)->state(), NmtState::kOperational);
}

}  // namespace
}  // namespace asv
