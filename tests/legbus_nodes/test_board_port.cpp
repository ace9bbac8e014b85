// The actuator board and a leg controller's port exchanging frames tick by tick (no bus): the loop, the watchdog,
// silence and NMT recovery, a stuck joint, the ESTOP, corrupt feedback (docs/legbus.md "The actuator side",
// "The loop").
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "asv/legbus/actuator_board.hpp"
#include "asv/legbus/leg_bus_port.hpp"

namespace asv::legbus {
namespace {

JointValues walk(int64_t k) {  // a smooth joint trajectory inside every field, 1 s period
  const double p = 2 * M_PI * static_cast<double>(k) / 100.0;
  return {0.11 + 0.04 * std::sin(p), 0.1 * std::cos(p), 0.05 * std::sin(p)};
}

struct Loop {
  ActuatorBoard board;
  LegBusPort port;
  int64_t now_us = 0;
  bool board_heard = true;                // the board's frames reach the port
  bool send_setpoints = true;             // the port's setpoints reach the board
  std::function<void(CanFrame&)> tamper;  // applied to the board's frames on the way
  std::vector<CanFrame> board_out;        // every frame the board sent, for inspection
  Loop(int leg, const JointValues& q0) : board(cfg(leg), q0), port(pcfg(leg)) {}
  static ActuatorBoardConfig cfg(int leg) {
    ActuatorBoardConfig c;
    c.leg = leg;
    return c;
  }
  static LegBusPortConfig pcfg(int leg) {
    LegBusPortConfig c;
    c.leg = leg;
    return c;
  }
  PortTick tick(int64_t k, const JointValues& q) {
    std::vector<CanFrame> out;
    board.advance(now_us, out);
    deliver(out);
    out.clear();
    if (auto n = port.nmt_request()) board.on_frame(*n, out);
    const CanFrame sp = port.setpoint(k, q, false, true);
    if (send_setpoints) board.on_frame(sp, out);
    board.on_frame(make_sync(), out);
    deliver(out);
    now_us += 10000;
    return port.end_tick(k, q);
  }
  void deliver(std::vector<CanFrame>& out) {
    for (CanFrame f : out) {
      board_out.push_back(f);
      if (!board_heard) continue;
      if (tamper) tamper(f);
      port.on_frame(f);
    }
  }
};

TEST(LegBusLoop, TheActuatorsFollowTheSetpointsToTheFrameResolution) {
  Loop l(3, walk(0));
  int valid = 0;
  for (int64_t k = 1; k <= 300; ++k) {
    const PortTick r = l.tick(k, walk(k));
    EXPECT_FALSE(r.actuator_fault) << "tick " << k;
    {  // tick 1: the boot-up heartbeat comes first, the controller's NMT start before the setpoint: it answers
      ASSERT_TRUE(r.feedback_valid) << "tick " << k;
      ++valid;
      EXPECT_LE(std::abs(r.tracking_error.d1), 0.5e-5 + 1e-12) << "tick " << k;  // half the 1e-5 m step
      EXPECT_LE(std::abs(r.tracking_error.d2), 0.5e-5 + 1e-12) << "tick " << k;
      EXPECT_LE(std::abs(r.tracking_error.theta), 0.5e-4 + 1e-12) << "tick " << k;  // half the 1e-4 rad step
    }
  }
  EXPECT_EQ(valid, 300);
  EXPECT_EQ(l.board.state(), NmtState::kOperational);
  EXPECT_EQ(l.port.feedback_checks().accepted, 300u);
  EXPECT_EQ(l.port.feedback_checks().rejected(), 0u);
  EXPECT_EQ(l.port.counters().clamps.total(), 0u);
  EXPECT_EQ(l.port.counters().faults, 0u);
  EXPECT_GE(l.port.counters().load_frames, 29u);  // every 0.1 s
  EXPECT_EQ(l.port.node_state(), NmtState::kOperational);
}

TEST(LegBusLoop, TheServoMovesAtMostItsRateAndReachesNearTargetsWithinTheTick) {
  ServoModel s;
  s.max_rate_d1 = 1.0;
  const JointValues a = servo_step({0, 0, 0}, {0.5, 0.01, -0.02}, s, 0.01);
  EXPECT_DOUBLE_EQ(a.d1, 0.01);  // 1 m/s x 10 ms
  EXPECT_DOUBLE_EQ(a.d2, 0.01);  // within 15 m/s x 10 ms: reached
  EXPECT_DOUBLE_EQ(a.theta, -0.02);
}

TEST(LegBusLoop, WithoutSetpointsTheWatchdogLocksSendsAnEmcyAndTheLegFaults) {
  Loop l(2, walk(0));
  for (int64_t k = 1; k <= 20; ++k) l.tick(k, walk(k));
  l.send_setpoints = false;
  PortTick r;
  int64_t fault_at = 0;
  for (int64_t k = 21; k <= 30; ++k) {
    r = l.tick(k, walk(k));
    if (r.actuator_fault && !fault_at) fault_at = k;
  }
  EXPECT_TRUE(l.board.watchdog_tripped());
  EXPECT_TRUE(l.board.holding());
  EXPECT_EQ(l.board.counters().watchdog_trips, 1u);
  ASSERT_EQ(l.port.emcy_history().size(), 1u);
  EXPECT_EQ(l.port.emcy_history()[0].error_code, emcy::kRpdoTimeout);
  // the feedback of ticks 21, 22 answers an old setpoint (tracking), tick 23 trips the watchdog
  EXPECT_EQ(fault_at, 22);
  EXPECT_TRUE(r.watchdog);
  // the lock holds the joints where they were
  const JointValues held = l.board.position();
  l.tick(31, walk(31));
  EXPECT_EQ(l.board.position().d1, held.d1);
  // setpoints again: the lock opens (EMCY error reset) and one good tick clears the fault... after the
  // controller's NMT reset and start brought the node back
  l.send_setpoints = true;
  int64_t clear_at = 0;
  for (int64_t k = 32; k <= 60 && !clear_at; ++k)
    if (!l.tick(k, walk(k)).actuator_fault) clear_at = k;
  EXPECT_GT(clear_at, 0);
  EXPECT_LE(clear_at, 36);
  EXPECT_FALSE(l.board.watchdog_tripped());
}

TEST(LegBusLoop, ASilentNodeFaultsAfterTwoTicksAndComesBackByNmtResetAndStart) {
  Loop l(5, walk(0));
  for (int64_t k = 1; k <= 20; ++k) ASSERT_FALSE(l.tick(k, walk(k)).actuator_fault);
  l.board_heard = false;
  PortTick r21 = l.tick(21, walk(21)), r22 = l.tick(22, walk(22));
  EXPECT_EQ(r21.bad, PortFault::kMissing);
  EXPECT_FALSE(r21.actuator_fault);
  EXPECT_TRUE(r22.actuator_fault);
  EXPECT_EQ(r22.fault_cause, PortFault::kMissing);
  const uint64_t nmt_before = l.port.counters().nmt_sent;
  for (int64_t k = 23; k <= 30; ++k) EXPECT_TRUE(l.tick(k, walk(k)).actuator_fault);
  EXPECT_EQ(l.port.counters().nmt_sent, nmt_before + 1);  // the reset, once (the retry comes after 20 ticks)
  l.board_heard = true;
  int64_t clear_at = 0;
  for (int64_t k = 31; k <= 60 && !clear_at; ++k)
    if (!l.tick(k, walk(k)).actuator_fault) clear_at = k;
  // the board, reset by the NMT of tick 23, waits in pre-operational; its next heartbeat (every 0.1 s = 10 ticks)
  // tells the controller, which starts it before that tick's setpoint: the tick answers
  EXPECT_GE(clear_at, 31);
  EXPECT_LE(clear_at, 31 + 10);
  EXPECT_EQ(l.board.state(), NmtState::kOperational);
}

TEST(LegBusLoop, AStuckJointFaultsOnceTheSetpointMovesAwayByTheTolerance) {
  Loop l(1, walk(0));
  for (int64_t k = 1; k <= 10; ++k) l.tick(k, walk(k));
  l.board.freeze_joint(1, true);  // d2 stops
  const double frozen = l.board.position().d2;
  int64_t observable = 0, fault_at = 0;
  for (int64_t k = 11; k <= 60 && !fault_at; ++k) {
    const PortTick r = l.tick(k, walk(k));
    if (!observable && std::abs(walk(k).d2 - frozen) > 1e-3) observable = k;
    if (r.actuator_fault) fault_at = k;
  }
  ASSERT_GT(observable, 0);
  // the board reports the frozen joint at once (status bit), so the fault follows the second bad tick
  EXPECT_EQ(fault_at, 12);
  EXPECT_LE(fault_at - 11, 3);
}

TEST(LegBusLoop, TheEstopStopsTheNodeAndTheControllerDoesNotRestartIt) {
  Loop l(4, walk(0));
  for (int64_t k = 1; k <= 10; ++k) l.tick(k, walk(k));
  std::vector<CanFrame> out;
  l.board.on_frame(make_estop(), out);
  l.port.on_frame(make_estop());
  EXPECT_EQ(l.board.state(), NmtState::kStopped);
  const uint64_t nmt_before = l.port.counters().nmt_sent;
  const JointValues held = l.board.position();
  bool faulted = false;
  for (int64_t k = 11; k <= 40; ++k) faulted = l.tick(k, walk(k)).actuator_fault || faulted;
  EXPECT_TRUE(faulted);
  EXPECT_EQ(l.board.state(), NmtState::kStopped);  // no reset, no start while the ESTOP stands
  EXPECT_EQ(l.port.counters().nmt_sent, nmt_before);
  EXPECT_EQ(l.board.position().d1, held.d1);  // locked where it stopped
  EXPECT_EQ(l.board.position().theta, held.theta);
  l.port.clear_estop();  // the operator: the controller starts its node again and walks on
  const PortTick r41 = l.tick(41, walk(41));
  EXPECT_EQ(l.board.state(), NmtState::kOperational);
  EXPECT_TRUE(r41.feedback_valid);
  // d2 has 0.165 m to go after the stop, more than 15 m/s x 10 ms: one more tick to catch up
  EXPECT_EQ(r41.bad, PortFault::kTracking);
  const PortTick r42 = l.tick(42, walk(42));
  EXPECT_EQ(r42.bad, PortFault::kNone);
  EXPECT_FALSE(r42.actuator_fault);
}

TEST(LegBusLoop, AnotherNodesStartAllReleasesTheEstopAndTheNodeIsResetAfterALaterFault) {
  Loop l(2, walk(0));
  for (int64_t k = 1; k <= 10; ++k) l.tick(k, walk(k));
  std::vector<CanFrame> out;
  l.board.on_frame(make_estop(), out);
  l.port.on_frame(make_estop());
  for (int64_t k = 11; k <= 20; ++k) l.tick(k, walk(k));
  EXPECT_EQ(l.board.state(), NmtState::kStopped);
  // the supervisor's release: NMT start all nodes, heard by the board and the controller alike
  const CanFrame start_all = make_nmt(NmtCommand::kStart, 0);
  out.clear();
  l.board.on_frame(start_all, out);
  l.port.on_frame(start_all);
  for (int64_t k = 21; k <= 24; ++k) l.tick(k, walk(k));
  EXPECT_EQ(l.board.state(), NmtState::kOperational);
  EXPECT_FALSE(l.tick(25, walk(25)).actuator_fault);
  // a later silence: the controller answers with the automatic NMT reset again (no ESTOP mark left)
  const uint64_t nmt_before = l.port.counters().nmt_sent;
  l.board_heard = false;
  bool faulted = false;
  for (int64_t k = 26; k <= 30; ++k) faulted = l.tick(k, walk(k)).actuator_fault || faulted;
  EXPECT_TRUE(faulted);
  EXPECT_GT(l.port.counters().nmt_sent, nmt_before);
}

TEST(LegBusLoop, CorruptFeedbackIsCountedAndOnlyARunOfEightRejectionsIsAFault) {
  Loop l(6, walk(0));
  int n = 0;
  l.tamper = [&n](CanFrame& f) {
    if (classify(f).kind == FrameKind::kFeedback && ++n % 10 == 0) f.data[0] ^= 0x5A;  // every tenth: bad CRC
  };
  for (int64_t k = 1; k <= 395; ++k) EXPECT_FALSE(l.tick(k, walk(k)).actuator_fault) << "tick " << k;
  EXPECT_EQ(l.port.feedback_checks().bad_crc, 39u);  // frames 10, 20, .. 390
  l.tamper = [](CanFrame& f) {
    if (classify(f).kind == FrameKind::kFeedback) f.data[0] ^= 0x5A;  // every one
  };
  int64_t fault_at = 0;
  for (int64_t k = 396; k <= 420 && !fault_at; ++k)
    if (l.tick(k, walk(k)).actuator_fault) fault_at = k;
  EXPECT_EQ(fault_at, 403);  // the eighth rejected tick in a row (396 .. 403)
}

}  // namespace
}  // namespace asv::legbus
