// CAN_FAULT_INJECT over LCM's memq:// to the VehicleNode that runs the actuator boards (docs/legbus.md "Faults"):
// refused without allow_fault_injection (counted, one WARNING EVENT), carried out on the board from the next
// bus_advance() (in the process: the next begin_tick()) with its duration, a babble flooding that board's bus, bad
// requests refused with the reason.
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <string>
#include <vector>

#include "asv/can_fault_inject_t.hpp"
#include "asv/event_t.hpp"
#include "asv/legbus/inproc_bus.hpp"
#include "asv/messages.hpp"
#include "asv/vehicle_node.hpp"

namespace asv {
namespace {

struct Rig {
  explicit Rig(bool allow, bool at_tick_start = false) : lcm("memq://"), subs(lcm, counters) {
    VehicleNodeOptions vo;
    vo.allow_fault_injection = allow;
    vo.can_faults_at_tick_start = at_tick_start;
    vehicle = std::make_unique<VehicleNode>(lcm, vo);
    board_end = bus.attach("actuator3");
    listener = bus.attach("listener");
    legbus::ActuatorBoardConfig c;
    c.tick = 0.01;
    vehicle->attach_bus(3, board_end.get(), c);
    subs.on<event_t>("EVENT", [this](const event_t& e, const std::string&) { events.push_back(e); });
  }
  void send(int8_t kind, int8_t leg, double duration = 0.0) {
    can_fault_inject_t m{};
    m.kind = kind;
    m.leg = leg;
    m.duration_s = duration;
    m.fraction = 1.0;
    m.id = 0x001;
    m.seed = 1;
    set_text(m.source, "test");
    publish(lcm, "CAN_FAULT_INJECT", m);
    pump();
  }
  void pump() {
    while (lcm.handleTimeout(0) > 0) {
    }
  }
  // the board's clock at tick k's start, then every frame on the bus; what the listener heard
  std::vector<legbus::Delivery> tick(int64_t k) {
    const double t0 = 0.01 * static_cast<double>(k - 1);
    bus.advance_to(t0);
    vehicle->bus_advance(static_cast<int64_t>(k - 1) * 10000);
    bus.run_until_idle(t0 + 0.01);
    std::vector<legbus::Delivery> got;
    listener->receive(got);
    return got;
  }
  lcm::LCM lcm;
  MessageCounters counters;
  Subscriptions subs;
  legbus::InprocBus bus;
  std::unique_ptr<legbus::InprocEndpoint> board_end, listener;
  std::unique_ptr<VehicleNode> vehicle;
  std::vector<event_t> events;
};

TEST(VehicleCanFaults, WithoutAllowFaultInjectionTheRequestIsCountedAndAnsweredByAWarning) {
  Rig r(false);
  r.send(can_fault_inject_t::KIND_SILENCE, 3);
  EXPECT_EQ(r.vehicle->counters().rejected, 1);
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events[0].severity, event_t::SEV_WARNING);
  EXPECT_EQ(r.events[0].kind, event_t::KIND_FAULT_INJECTED);
  EXPECT_NE(get_text(r.events[0].text).find("--allow-fault-injection"), std::string::npos);
  r.tick(1);
  EXPECT_FALSE(r.vehicle->board(3)->any_fault());
}

TEST(VehicleCanFaults, SilenceActsFromTheNextTickAndEndsAfterItsDuration) {
  Rig r(true);
  EXPECT_FALSE(r.tick(1).empty());  // the boot-up heartbeat
  r.send(can_fault_inject_t::KIND_SILENCE, 3, 0.19);
  EXPECT_TRUE(r.events.empty());
  EXPECT_FALSE(r.vehicle->board(3)->fault_active(legbus::BoardFault::kSilence));  // not before the tick
  for (int64_t k = 2; k <= 20; ++k) {
    EXPECT_TRUE(r.tick(k).empty()) << k;  // no heartbeat at tick 11 (0.1 s)
    EXPECT_TRUE(r.vehicle->board(3)->fault_active(legbus::BoardFault::kSilence)) << k;
  }
  EXPECT_EQ(r.vehicle->can_faults_applied(), 1);
  // 0.19 s after tick 2's start: tick 21 (0.2 s), whose heartbeat goes out again
  const auto got = r.tick(21);
  EXPECT_FALSE(r.vehicle->board(3)->any_fault());
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].frame.id, 0x703u);
}

TEST(VehicleCanFaults, InTheProcessAFaultWaitsForTheNextTickStart) {
  // asv_vehicle: bus_advance() runs at every poll, begin_tick() at each LEG_COMMAND; the fault starts with the tick
  Rig r(true, true);
  r.tick(1);
  r.send(can_fault_inject_t::KIND_SILENCE, 3);
  for (int64_t us : {10000, 12000, 19000}) r.vehicle->bus_advance(us);
  EXPECT_FALSE(r.vehicle->board(3)->fault_active(legbus::BoardFault::kSilence));
  EXPECT_EQ(r.vehicle->can_faults_applied(), 0);
  r.vehicle->begin_tick(20000);
  EXPECT_TRUE(r.vehicle->board(3)->fault_active(legbus::BoardFault::kSilence));
  EXPECT_EQ(r.vehicle->can_faults_applied(), 1);
  r.send(can_fault_inject_t::KIND_CLEAR, 3);
  r.vehicle->bus_advance(25000);
  EXPECT_TRUE(r.vehicle->board(3)->fault_active(legbus::BoardFault::kSilence));
  r.vehicle->begin_tick(30000);
  EXPECT_FALSE(r.vehicle->board(3)->any_fault());
  EXPECT_EQ(r.vehicle->can_faults_applied(), 2);
}

TEST(VehicleCanFaults, ABabbleFloodsTheBoardsBusForItsDuration) {
  Rig r(true);
  r.tick(1);
  r.send(can_fault_inject_t::KIND_BABBLE, 3, 0.025);
  std::size_t flood = 0;
  for (int64_t k = 2; k <= 6; ++k)
    for (const auto& d : r.tick(k)) flood += d.frame.id == 0x001;
  // 25 ms of 135 us frames back to back: 186 frames (the last one begun before the end)
  EXPECT_EQ(flood, 186u);
  EXPECT_EQ(r.vehicle->babbler(3)->sent(), 186u);
  EXPECT_FALSE(r.vehicle->babbler(3)->active(0.06));
}

TEST(VehicleCanFaults, BadRequestsAreRefusedWithTheReason) {
  Rig r(true);
  r.send(can_fault_inject_t::KIND_SILENCE, 9);
  r.send(can_fault_inject_t::KIND_SILENCE, 2);  // no board of leg 2 on this rig
  r.send(can_fault_inject_t::KIND_BUSOFF, 3, 0.0);
  r.send(42, 3);
  ASSERT_EQ(r.events.size(), 4u);
  EXPECT_NE(get_text(r.events[0].text).find("leg 9 is not 1..6"), std::string::npos);
  EXPECT_NE(get_text(r.events[1].text).find("no actuator board of leg 2"), std::string::npos);
  EXPECT_NE(get_text(r.events[2].text).find("duration_s > 0"), std::string::npos);
  EXPECT_NE(get_text(r.events[3].text).find("kind 42"), std::string::npos);
  EXPECT_EQ(r.vehicle->counters().rejected, 4);
  r.tick(1);
  EXPECT_FALSE(r.vehicle->board(3)->any_fault());
}

}  // namespace
}  // namespace asv
