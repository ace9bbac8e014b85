// The bus faults of an actuator board against a leg controller's port, tick by tick (no bus): silence, a stuck
// joint, corrupt frames (the N-rejections rule both sides of its threshold), a stale counter, bus-off and its
// rejoin; and the babbling node on the timed inproc bus (docs/legbus.md "Faults").
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "asv/legbus/actuator_board.hpp"
#include "asv/legbus/babbler.hpp"
#include "asv/legbus/inproc_bus.hpp"
#include "asv/legbus/leg_bus_port.hpp"

namespace asv::legbus {
namespace {

JointValues walk(int64_t k) {  // a smooth joint trajectory inside every field, 1 s period
  const double p = 2 * M_PI * static_cast<double>(k) / 100.0;
  return {0.11 + 0.04 * std::sin(p), 0.1 * std::cos(p), 0.05 * std::sin(p)};
}

// One board and its port at 100 Hz: each tick the board's clock, the controller's NMT, the setpoint, SYNC, the
// board's answers to the port.
struct Loop {
  ActuatorBoard board;
  LegBusPort port;
  int64_t now_us = 0;
  std::vector<CanFrame> sent;  // every frame the board put on the bus
  explicit Loop(int leg) : board(cfg(leg), walk(0)), port(pcfg(leg)) {}
  static ActuatorBoardConfig cfg(int leg) {
    ActuatorBoardConfig c;
    c.leg = leg;
    return c;
  }
  static LegBusPortConfig pcfg(int leg) {
    LegBusPortConfig c;
    c.leg = leg;
    c.reject_ticks = reject_ticks_for(100.0);
    return c;
  }
  void deliver(const std::vector<CanFrame>& out) {
    for (const CanFrame& f : out) {
      sent.push_back(f);
      port.on_frame(f);
    }
  }
  // the start of tick k: the board's clock (fault ends, heartbeats); a fault injected now acts in this tick
  void start(int64_t k) {
    now_us = (k - 1) * 10000;
    std::vector<CanFrame> out;
    board.advance(now_us, out);
    deliver(out);
  }
  PortTick rest(int64_t k) {
    std::vector<CanFrame> out;
    if (auto n = port.nmt_request()) board.on_frame(*n, out);
    board.on_frame(port.setpoint(k, walk(k), false, true), out);
    board.on_frame(make_sync(), out);
    deliver(out);
    return port.end_tick(k, walk(k));
  }
  PortTick tick(int64_t k) {
    start(k);
    return rest(k);
  }
  void inject(BoardFaultSpec f) {
    std::vector<CanFrame> out;
    board.inject(f, out);
    deliver(out);
  }
  void clear() {
    std::vector<CanFrame> out;
    board.clear_faults(out);
    deliver(out);
  }
  bool emcy_seen(uint16_t code) const {
    for (const Emcy& e : port.emcy_history())
      if (e.error_code == code) return true;
    return false;
  }
};

BoardFaultSpec spec(BoardFault kind, double duration = 0.0) {
  BoardFaultSpec s;
  s.kind = kind;
  s.duration = duration;
  return s;
}

// Runs ticks from..to; the first tick whose verdict is an actuator fault (0: none).
int64_t first_fault(Loop& l, int64_t from, int64_t to) {
  for (int64_t k = from; k <= to; ++k)
    if (l.tick(k).actuator_fault) return k;
  return 0;
}
int64_t first_clear(Loop& l, int64_t from, int64_t to) {
  for (int64_t k = from; k <= to; ++k)
    if (!l.tick(k).actuator_fault) return k;
  return 0;
}

TEST(BoardFaults, TheCorruptRuleNHoldsFalseFaultsBelowOneInAHundredHours) {
  EXPECT_EQ(reject_ticks_for(100.0), 8);   // 0.1^8 x 360,000 = 0.0036 < 0.01; 0.1^7 x 360,000 = 0.036
  EXPECT_EQ(reject_ticks_for(1000.0), 9);  // 0.1^9 x 3.6e6 = 0.0036; 0.1^8 x 3.6e6 = 0.036
  EXPECT_EQ(reject_ticks_for(50.0), 8);    // 0.1^7 x 180,000 = 0.018
  EXPECT_EQ(reject_ticks_for(10000.0), 10);
  EXPECT_THROW(reject_ticks_for(0.0), std::invalid_argument);
}

TEST(BoardFaults, SilenceFaultsInTwoTicksTheResetLocksTheJointsAndTheEndBringsTheNodeBack) {
  Loop l(3);
  for (int64_t k = 1; k <= 20; ++k) ASSERT_FALSE(l.tick(k).actuator_fault) << k;
  l.start(21);
  l.inject(spec(BoardFault::kSilence, 0.3));  // from tick 21's start for 30 ticks
  const std::size_t before = l.sent.size();
  const PortTick r21 = l.rest(21);
  EXPECT_EQ(r21.bad, PortFault::kMissing);  // observable at once: tick 21's feedback is missing
  EXPECT_FALSE(r21.actuator_fault);
  const PortTick r22 = l.tick(22);
  EXPECT_TRUE(r22.actuator_fault);  // detected on the second tick: latency 2 from the observable tick
  EXPECT_EQ(r22.fault_cause, PortFault::kMissing);
  const JointValues held = l.board.position();
  for (int64_t k = 23; k <= 50; ++k) EXPECT_TRUE(l.tick(k).actuator_fault) << k;
  EXPECT_EQ(l.sent.size(), before);  // nothing: no feedback, no heartbeat, no EMCY
  // feedback 21 and 22, the boot-up after each NMT reset (ticks 23, 42), the heartbeats of ticks 31 and 41
  EXPECT_EQ(l.board.counters().suppressed, 6u);
  // the controller's NMT reset (tick 23) put the board in pre-operational: the joints are locked
  EXPECT_EQ(l.board.state(), NmtState::kPreOperational);
  EXPECT_EQ(l.board.position().d1, held.d1);
  EXPECT_EQ(l.board.position().d2, held.d2);
  EXPECT_EQ(l.board.position().theta, held.theta);
  // the fault ends at tick 51's start; the board's next heartbeat (pre-operational) makes the controller start it
  const int64_t clear_at = first_clear(l, 51, 80);
  EXPECT_GE(clear_at, 51);
  EXPECT_LE(clear_at, 51 + 10);  // heartbeats every 0.1 s
  EXPECT_FALSE(l.board.fault_active(BoardFault::kSilence));
  EXPECT_EQ(l.board.state(), NmtState::kOperational);
  EXPECT_GE(l.port.counters().nmt_sent, 3u);  // start at boot, reset at the fault, start after the end
}

TEST(BoardFaults, AStuckJointIsAFollowingErrorOnlyOnceTheSetpointMovesAwayAndEndsWithTheClear) {
  Loop l(1);
  for (int64_t k = 1; k <= 10; ++k) l.tick(k);
  BoardFaultSpec s = spec(BoardFault::kStuck);
  s.joint = 0;  // d1: walk() moves it by 2.5 mm a tick at k = 11, little near its turning points
  l.start(11);
  l.inject(s);
  const double frozen = l.board.position().d1;
  int64_t observable = 0, fault_at = 0;
  for (int64_t k = 11; k <= 60 && !fault_at; ++k) {
    if (k > 11) l.start(k);
    const PortTick r = l.rest(k);
    if (!observable && std::abs(walk(k).d1 - frozen) > 1e-3) observable = k;
    if (r.actuator_fault) fault_at = k;
  }
  ASSERT_GT(observable, 0);
  EXPECT_EQ(fault_at, observable + 1);  // two bad ticks from the first observable one
  EXPECT_TRUE(l.emcy_seen(emcy::kFollowingError));
  EXPECT_EQ(l.board.position().d1, frozen);
  EXPECT_GT(l.board.counters().following_errors, 0u);
  l.clear();
  const int64_t clear_at = first_clear(l, fault_at + 1, fault_at + 10);
  EXPECT_GT(clear_at, 0);
  EXPECT_LE(clear_at - fault_at, 2);
  EXPECT_NE(l.board.position().d1, frozen);
}

TEST(BoardFaults, AStuckJointWhoseSetpointStaysIsNotObservable) {
  Loop l(2);
  for (int64_t k = 1; k <= 10; ++k) l.tick(k);
  BoardFaultSpec s = spec(BoardFault::kStuck);
  s.joint = 1;
  l.start(11);
  l.inject(s);
  // the controller holds every joint where it is (a foot in level support keeps d1): nothing to follow
  const JointValues q = l.board.position();
  for (int64_t k = 11; k <= 40; ++k) {
    l.start(k);
    std::vector<CanFrame> out;
    l.board.on_frame(l.port.setpoint(k, q, true, true), out);
    l.board.on_frame(make_sync(), out);
    l.deliver(out);
    EXPECT_FALSE(l.port.end_tick(k, q).actuator_fault) << k;
  }
  EXPECT_EQ(l.board.counters().following_errors, 0u);
}

TEST(BoardFaults, FullCorruptionIsDetectedAtTheNthRejectedTick) {
  Loop l(6);
  for (int64_t k = 1; k <= 20; ++k) l.tick(k);
  BoardFaultSpec s = spec(BoardFault::kCorrupt);
  s.fraction = 1.0;
  l.start(21);
  l.inject(s);
  l.rest(21);
  const int64_t fault_at = first_fault(l, 22, 60);
  EXPECT_EQ(fault_at, 21 + reject_ticks_for(100.0) - 1);  // tick 28: the eighth corrupt tick in a row
  EXPECT_EQ(l.port.feedback_checks().bad_crc, 8u);
  l.clear();
  const int64_t clear_at = first_clear(l, fault_at + 1, fault_at + 40);
  EXPECT_GT(clear_at, 0);
  EXPECT_LE(clear_at - fault_at, 12);  // reset at the fault, start on the next heartbeat (0.1 s)
}

TEST(BoardFaults, OneFrameInTenCorruptIsCountedButNeverAFaultOverThreeSeeds) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    Loop l(4);
    for (int64_t k = 1; k <= 10; ++k) l.tick(k);
    BoardFaultSpec s = spec(BoardFault::kCorrupt);
    s.fraction = 0.1;
    s.seed = seed;
    l.start(11);
    l.inject(s);
    l.rest(11);
    const int64_t ticks = 20000;  // 200 s at 100 Hz
    for (int64_t k = 12; k < 11 + ticks; ++k)
      ASSERT_FALSE(l.tick(k).actuator_fault) << "seed " << seed << " tick " << k;
    const double bad = static_cast<double>(l.port.feedback_checks().bad_crc);
    EXPECT_NEAR(bad / ticks, 0.1, 5 * std::sqrt(0.1 * 0.9 / ticks)) << "seed " << seed;  // five sigma
    EXPECT_EQ(l.port.counters().faults, 0u);
    EXPECT_EQ(l.board.counters().corrupted, l.port.feedback_checks().bad_crc);
  }
}

TEST(BoardFaults, TheSameSeedCorruptsTheSameFrames) {
  auto run = [](uint64_t seed) {
    Loop l(5);
    for (int64_t k = 1; k <= 5; ++k) l.tick(k);
    BoardFaultSpec s = spec(BoardFault::kCorrupt);
    s.fraction = 0.3;
    s.seed = seed;
    l.inject(s);
    std::vector<bool> bad;
    for (int64_t k = 6; k <= 200; ++k) bad.push_back(!l.tick(k).feedback_valid);
    return bad;
  };
  EXPECT_EQ(run(7), run(7));
  EXPECT_NE(run(7), run(8));
}

TEST(BoardFaults, AStaleCounterFaultsInTwoTicksFromTheFirstRepeat) {
  Loop l(2);
  for (int64_t k = 1; k <= 20; ++k) l.tick(k);
  l.start(21);
  l.inject(spec(BoardFault::kStale, 0.2));
  const PortTick r21 = l.rest(21);
  EXPECT_EQ(r21.bad, PortFault::kStale);  // observable at once: tick 21's feedback repeats tick 20's counter
  const PortTick r22 = l.tick(22);
  EXPECT_TRUE(r22.actuator_fault);
  EXPECT_EQ(r22.fault_cause, PortFault::kStale);
  EXPECT_GE(l.port.feedback_checks().repeated, 2u);
  const int64_t end = 21 + 20;  // 0.2 s
  for (int64_t k = 23; k < end; ++k) l.tick(k);
  const int64_t clear_at = first_clear(l, end, end + 30);
  EXPECT_GT(clear_at, 0);
  EXPECT_LE(clear_at - end, 21);  // the counter moves again: resynchronised, or reset and started
}

TEST(BoardFaults, BusOffHoldsTheJointsAndRejoinsAfterItsTimeWithBootUpAndEmcy) {
  Loop l(5);
  for (int64_t k = 1; k <= 20; ++k) l.tick(k);
  l.start(21);
  l.inject(spec(BoardFault::kBusOff, 0.25));
  const JointValues held = l.board.position();
  EXPECT_FALSE(l.rest(21).actuator_fault);
  EXPECT_TRUE(l.tick(22).actuator_fault);
  for (int64_t k = 23; k <= 45; ++k) {
    EXPECT_TRUE(l.tick(k).actuator_fault);
    EXPECT_EQ(l.board.position().d2, held.d2);  // off the bus: no SYNC, no motion
  }
  EXPECT_GT(l.board.counters().ignored, 0u);
  EXPECT_EQ(l.board.counters().bus_off_rejoins, 0u);
  const int64_t clear_at = first_clear(l, 46, 70);  // 0.25 s after tick 21's start: tick 46
  EXPECT_EQ(l.board.counters().bus_off_rejoins, 1u);
  EXPECT_TRUE(l.emcy_seen(emcy::kRecoveredFromBusOff));
  EXPECT_EQ(clear_at, 46);  // boot-up at the rejoin, the controller's start before that tick's setpoint
  EXPECT_EQ(l.board.state(), NmtState::kOperational);
}

TEST(BoardFaults, BadInjectionsAreRefusedWithTheReason) {
  Loop l(1);
  BoardFaultSpec s = spec(BoardFault::kStuck);
  s.joint = 3;
  EXPECT_THROW(l.inject(s), std::invalid_argument);
  s = spec(BoardFault::kCorrupt);
  s.fraction = 1.5;
  EXPECT_THROW(l.inject(s), std::invalid_argument);
  EXPECT_THROW(l.inject(spec(BoardFault::kBusOff, 0.0)), std::invalid_argument);
  EXPECT_FALSE(l.board.any_fault());
}

TEST(Babbler, FillsTheBusToTheHorizonWithoutPilingUp) {
  Babbler b(0x001, 1e6);
  EXPECT_DOUBLE_EQ(b.frame_time(), 135e-6);
  b.start(0.0, 0.025);
  std::vector<CanFrame> out;
  b.fill(0.0, 0.01, out);
  EXPECT_EQ(out.size(), 75u);  // ceil(10 ms / 135 us)
  out.clear();
  b.fill(0.01, 0.02, out);
  EXPECT_EQ(out.size(), 74u);  // from where the last one ends (10.125 ms) to 20 ms
  out.clear();
  b.fill(0.02, 0.03, out);
  EXPECT_EQ(out.size(), 37u);  // up to the flood's end at 25 ms
  out.clear();
  b.fill(0.03, 0.04, out);
  EXPECT_TRUE(out.empty());
  EXPECT_THROW(Babbler(0x800, 1e6), std::invalid_argument);
}

TEST(Babbler, OnTheTimedBusItStarvesHigherIdentifiersAndDelaysLowerOnesByOneFrame) {
  InprocBus bus;
  auto node = bus.attach("babbler"), feedback = bus.attach("actuator1"), nmt = bus.attach("leg1"),
       listener = bus.attach("listener");
  Babbler b(0x010, 1e6);
  b.start(0.0, 0.005);
  std::vector<CanFrame> flood;
  b.fill(0.0, 0.01, flood);
  for (const CanFrame& f : flood) node->send(f);
  CanFrame fb;
  fb.id = 0x181;
  fb.dlc = 8;
  feedback->send(fb);
  bus.advance_to(0.0002);  // one babble frame on the wire, the next one pending
  CanFrame stop = make_nmt(NmtCommand::kResetNode, 1);
  nmt->send(stop);
  bus.run_until_idle();
  std::vector<Delivery> got;
  listener->receive(got);
  double fb_at = -1, nmt_at = -1;
  for (const Delivery& d : got) {
    if (d.frame.id == 0x181) fb_at = d.time;
    if (d.frame.id == 0x000) nmt_at = d.time;
  }
  // the feedback waits for the whole flood (38 frames, 5.13 ms) and the NMT, then takes its own 135 us
  EXPECT_NEAR(fb_at, 38 * 135e-6 + 75e-6 + 135e-6, 1e-9);
  // NMT beats the babble: it waits for the frame on the wire (ends at 270 us) and takes its 75 us
  EXPECT_NEAR(nmt_at, 2 * 135e-6 + 75e-6, 1e-9);
}

}  // namespace
}  // namespace asv::legbus
