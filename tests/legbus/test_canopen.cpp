// CiA 301 identifiers and frames of the leg bus (docs/legbus.md, "Identifiers" and "CANopen frames").
#include <gtest/gtest.h>

#include <set>

#include "asv/legbus/canopen.hpp"

using namespace asv::legbus;

namespace {

TEST(Identifiers, CiA301PredefinedConnectionSet) {
  EXPECT_EQ(actuator_node(4), 4);
  EXPECT_EQ(leg_controller_node(4), 0x14);
  EXPECT_EQ(feedback_id(1), 0x181u);
  EXPECT_EQ(setpoint_id(6), 0x206u);
  EXPECT_EQ(load_id(3), 0x283u);
  EXPECT_EQ(emcy_id(2), 0x082u);
  EXPECT_EQ(heartbeat_id(leg_controller_node(6)), 0x716u);
  // priority: feedback and setpoints beat load and heartbeat on every leg
  for (int a = 1; a <= kLegs; ++a)
    for (int b = 1; b <= kLegs; ++b) {
      EXPECT_LT(feedback_id(a), load_id(b));
      EXPECT_LT(setpoint_id(a), load_id(b));
      EXPECT_LT(load_id(a), heartbeat_id(actuator_node(b)));
    }
  // every identifier of the leg bus is distinct
  std::set<uint32_t> ids = {kNmtId, kSyncId};
  size_t n = 2;
  for (int leg = 1; leg <= kLegs; ++leg) {
    for (uint32_t id : {feedback_id(leg), setpoint_id(leg), load_id(leg), emcy_id(actuator_node(leg)),
                        emcy_id(leg_controller_node(leg)), heartbeat_id(actuator_node(leg)),
                        heartbeat_id(leg_controller_node(leg))}) {
      ids.insert(id);
      ++n;
    }
  }
  EXPECT_EQ(ids.size(), n);
}

TEST(Nmt, EstopIsStopAllNodes) {
  const CanFrame f = make_estop();
  EXPECT_EQ(f.id, 0x000u);
  EXPECT_EQ(f.dlc, 2);
  EXPECT_EQ(f.data[0], 0x02);
  EXPECT_EQ(f.data[1], 0x00);
  const auto p = parse_nmt(f);
  ASSERT_TRUE(p.ok()) << p.why;
  EXPECT_EQ(p.value.command, NmtCommand::kStop);
  for (uint8_t node : {uint8_t{1}, uint8_t{6}, uint8_t{0x11}}) EXPECT_TRUE(p.value.addresses(node));
}

TEST(Nmt, BuildParseEveryCommand) {
  for (NmtCommand c : {NmtCommand::kStart, NmtCommand::kStop, NmtCommand::kEnterPreOperational, NmtCommand::kResetNode,
                       NmtCommand::kResetCommunication}) {
    const auto p = parse_nmt(make_nmt(c, 3));
    ASSERT_TRUE(p.ok()) << p.why;
    EXPECT_EQ(p.value.command, c);
    EXPECT_EQ(p.value.node, 3);
    EXPECT_TRUE(p.value.addresses(3));
    EXPECT_FALSE(p.value.addresses(4));
  }
}

TEST(Nmt, StrictParsing) {
  CanFrame f = make_nmt(NmtCommand::kStart, 1);
  f.dlc = 3;
  auto p = parse_nmt(f);
  EXPECT_EQ(p.reject, Reject::kWrongDlc);
  EXPECT_NE(p.why.find("DLC 3, expected a data frame with DLC 2"), std::string::npos) << p.why;
  f = make_nmt(NmtCommand::kStart, 1);
  f.data[0] = 0x03;
  p = parse_nmt(f);
  EXPECT_EQ(p.reject, Reject::kUnknownCommand);
  EXPECT_NE(p.why.find("0x03 unknown"), std::string::npos) << p.why;
  f = make_nmt(NmtCommand::kStart, 128);
  EXPECT_EQ(parse_nmt(f).reject, Reject::kBadNode);
  f = make_nmt(NmtCommand::kStart, 1);
  f.remote = true;
  EXPECT_EQ(parse_nmt(f).reject, Reject::kWrongDlc);
  f.remote = false;
  f.extended = true;
  EXPECT_EQ(parse_nmt(f).reject, Reject::kWrongId);
  f.extended = false;
  f.id = 0x001;
  EXPECT_EQ(parse_nmt(f).reject, Reject::kWrongId);
}

TEST(Nmt, SlaveStateMachine) {
  using S = NmtState;
  EXPECT_EQ(nmt_next_state(S::kPreOperational, NmtCommand::kStart), S::kOperational);
  EXPECT_EQ(nmt_next_state(S::kOperational, NmtCommand::kStop), S::kStopped);
  EXPECT_EQ(nmt_next_state(S::kStopped, NmtCommand::kStart), S::kOperational);
  EXPECT_EQ(nmt_next_state(S::kStopped, NmtCommand::kEnterPreOperational), S::kPreOperational);
  EXPECT_EQ(nmt_next_state(S::kOperational, NmtCommand::kResetNode), S::kBootUp);
  EXPECT_EQ(nmt_next_state(S::kStopped, NmtCommand::kResetCommunication), S::kBootUp);
  EXPECT_EQ(nmt_next_state(S::kBootUp, NmtCommand::kStart), S::kBootUp);  // initialising: no commands
}

TEST(Sync, WithAndWithoutCounter) {
  CanFrame f = make_sync();
  EXPECT_EQ(f.id, 0x080u);
  EXPECT_EQ(f.dlc, 0);
  EXPECT_TRUE(parse_sync(f).ok());
  EXPECT_EQ(parse_sync(f).value.counter, 0);
  f = make_sync(240);
  EXPECT_EQ(f.dlc, 1);
  EXPECT_EQ(parse_sync(f).value.counter, 240);
  f.data[0] = 241;
  EXPECT_EQ(parse_sync(f).reject, Reject::kBadValue);
  f.data[0] = 0;
  EXPECT_EQ(parse_sync(f).reject, Reject::kBadValue);
  f.dlc = 2;
  EXPECT_EQ(parse_sync(f).reject, Reject::kWrongDlc);
}

TEST(Emcy, Cia301Layout) {
  Emcy e;
  e.node = 4;
  e.error_code = emcy::kRpdoTimeout;
  e.error_register = emcy::kRegGeneric | emcy::kRegCommunication;
  e.manufacturer = {1, 2, 3, 4, 5};
  const CanFrame f = make_emcy(e);
  EXPECT_EQ(f.id, 0x084u);
  EXPECT_EQ(f.dlc, 8);
  EXPECT_EQ(f.data[0], 0x50);  // error code little-endian
  EXPECT_EQ(f.data[1], 0x82);
  EXPECT_EQ(f.data[2], 0x11);
  EXPECT_EQ(f.data[7], 5);
  const auto p = parse_emcy(f);
  ASSERT_TRUE(p.ok()) << p.why;
  EXPECT_EQ(p.value.node, 4);
  EXPECT_EQ(p.value.error_code, 0x8250);
  EXPECT_EQ(p.value.manufacturer[2], 3);
  CanFrame g = f;
  g.dlc = 4;
  EXPECT_EQ(parse_emcy(g).reject, Reject::kWrongDlc);
  g = f;
  g.id = 0x080 + 0x30;  // not a leg bus node
  EXPECT_EQ(parse_emcy(g).reject, Reject::kWrongId);
  EXPECT_EQ(parse_emcy(make_sync()).reject, Reject::kWrongId);
}

TEST(Heartbeat, StatesAndStrictParsing) {
  for (NmtState s : {NmtState::kBootUp, NmtState::kStopped, NmtState::kOperational, NmtState::kPreOperational}) {
    const auto p = parse_heartbeat(make_heartbeat(0x12, s));
    ASSERT_TRUE(p.ok()) << p.why;
    EXPECT_EQ(p.value.node, 0x12);
    EXPECT_EQ(p.value.state, s);
  }
  CanFrame f = make_heartbeat(1, NmtState::kOperational);
  EXPECT_EQ(f.id, 0x701u);
  EXPECT_EQ(f.data[0], 0x05);
  f.data[0] = 0x06;
  auto p = parse_heartbeat(f);
  EXPECT_EQ(p.reject, Reject::kBadState);
  EXPECT_NE(p.why.find("0x06 unknown"), std::string::npos) << p.why;
  f.dlc = 0;
  EXPECT_EQ(parse_heartbeat(f).reject, Reject::kWrongDlc);
}

TEST(Classify, EveryFrameOfTheLegBus) {
  auto kind = [](uint32_t id) {
    CanFrame f;
    f.id = id;
    return classify(f);
  };
  EXPECT_EQ(kind(0x000).kind, FrameKind::kNmt);
  EXPECT_EQ(kind(0x080).kind, FrameKind::kSync);
  EXPECT_EQ(kind(0x083).kind, FrameKind::kEmcy);
  EXPECT_EQ(kind(0x083).leg, 3);
  EXPECT_EQ(kind(0x095).kind, FrameKind::kEmcy);
  EXPECT_EQ(kind(0x095).leg, 5);
  EXPECT_EQ(kind(0x095).node, 0x15);
  EXPECT_EQ(kind(0x186).kind, FrameKind::kFeedback);
  EXPECT_EQ(kind(0x201).kind, FrameKind::kSetpoint);
  EXPECT_EQ(kind(0x284).kind, FrameKind::kLoad);
  EXPECT_EQ(kind(0x716).kind, FrameKind::kHeartbeat);
  EXPECT_EQ(kind(0x716).leg, 6);
  for (uint32_t id : {0x001u, 0x087u, 0x187u, 0x211u, 0x300u, 0x717u, 0x7FFu})
    EXPECT_EQ(kind(id).kind, FrameKind::kUnknown) << id;
  CanFrame ext;
  ext.id = 0x201;
  ext.extended = true;
  EXPECT_EQ(classify(ext).kind, FrameKind::kUnknown);
}

}  // namespace
