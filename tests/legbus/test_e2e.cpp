// AUTOSAR E2E profile 2 on the leg bus (docs/legbus.md, "E2E protection").
#include <gtest/gtest.h>

#include <random>
#include <set>
#include <vector>

#include "asv/legbus/codec.hpp"
#include "asv/legbus/e2e.hpp"

using namespace asv::legbus;
using namespace asv::legbus::e2e;

namespace {

// the check values of AUTOSAR's CRC specification (Crc_CalculateCRC8H2F)
TEST(Crc8H2F, AutosarCheckValues) {
  struct V {
    std::vector<uint8_t> data;
    uint8_t crc;
  };
  const std::vector<V> vs = {{{0x00, 0x00, 0x00, 0x00}, 0x12},
                             {{0xF2, 0x01, 0x83}, 0xC2},
                             {{0x0F, 0xAA, 0x00, 0x55}, 0xC6},
                             {{0x00, 0xFF, 0x55, 0x11}, 0x77},
                             {{0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF}, 0x11},
                             {{0x92, 0x6B, 0x55}, 0x33},
                             {{0xFF, 0xFF, 0xFF, 0xFF}, 0x6C},
                             {{'1', '2', '3', '4', '5', '6', '7', '8', '9'}, 0xDF}};
  for (const V& v : vs) EXPECT_EQ(crc8h2f(v.data.data(), v.data.size()), v.crc);
  // chained as AUTOSAR does: the CRC of the concatenation
  const uint8_t d[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc8h2f(d + 4, 5, crc8h2f(d, 4)), 0xDF);
}

TEST(DataIdTable, InjectiveOverEveryProtectedFrameAndCounter) {
  std::set<int> ids;
  int frames = 0;
  for (int leg = 1; leg <= kLegs; ++leg) {
    for (uint32_t id : {feedback_id(leg), setpoint_id(leg)}) {
      ASSERT_TRUE(is_protected(id));
      ++frames;
      for (int c = 0; c < kCounterModulo; ++c) ids.insert(data_id(id, static_cast<uint8_t>(c)));
    }
  }
  EXPECT_EQ(frames, kProtectedFrames);
  EXPECT_EQ(ids.size(), static_cast<size_t>(kProtectedFrames * kCounterModulo));  // 192 distinct IDs
  EXPECT_EQ(*ids.begin(), 0);
  EXPECT_EQ(*ids.rbegin(), 191);
  for (uint32_t id : {kNmtId, kSyncId, load_id(1), heartbeat_id(1), 0x180u, 0x187u, 0x200u, 0x207u})
    EXPECT_FALSE(is_protected(id)) << id;
}

TEST(Protect, AFrameUnderAnotherProtectedIdOrCounterNeverPassesTheCrc) {
  // distinct data IDs change the last CRC input byte; CRC-8H2F maps a one-byte change to a non-zero change
  std::mt19937 rng(7);
  for (int trial = 0; trial < 500; ++trial) {
    CanFrame f;
    f.id = setpoint_id(1 + trial % kLegs);
    f.dlc = 8;
    for (auto& b : f.data) b = static_cast<uint8_t>(rng());
    ASSERT_TRUE(protect(f, static_cast<uint8_t>(trial % 16)));
    for (int leg = 1; leg <= kLegs; ++leg) {
      for (uint32_t other : {feedback_id(leg), setpoint_id(leg)}) {
        CanFrame g = f;
        g.id = other;
        Receiver rx(other);
        EXPECT_EQ(rx.check(g), other == f.id ? Status::kInitial : Status::kBadCrc);
      }
    }
  }
}

TEST(Protect, AnAlteredCounterNibbleNeverPassesTheCrc) {
  // the counter and the data ID change together: none of the 15 two-byte differences has a zero CRC
  std::mt19937 rng(8);
  for (int trial = 0; trial < 200; ++trial) {
    const uint32_t id = trial % 2 ? feedback_id(1 + trial % kLegs) : setpoint_id(1 + trial % kLegs);
    CanFrame f;
    f.id = id;
    f.dlc = 8;
    for (auto& b : f.data) b = static_cast<uint8_t>(rng());
    const uint8_t c = static_cast<uint8_t>(rng() % 16);
    ASSERT_TRUE(protect(f, c));
    for (int e = 1; e < 16; ++e) {
      CanFrame g = f;
      g.data[1] = static_cast<uint8_t>(g.data[1] ^ e);
      EXPECT_NE(g.data[0], profile2_crc(g, data_id(id, counter_of(g)))) << trial << " " << e;
    }
  }
}

TEST(Protect, RefusesUnprotectedFrames) {
  CanFrame f;
  f.id = load_id(1);
  f.dlc = 8;
  EXPECT_FALSE(protect(f, 1));
  f.id = setpoint_id(1);
  f.dlc = 7;
  EXPECT_FALSE(protect(f, 1));
  f.dlc = 8;
  f.extended = true;
  EXPECT_FALSE(protect(f, 1));
}

TEST(Sender, CounterIncrementsPerFrameAndWrapsAt16) {
  Sender s;
  CanFrame f;
  f.id = feedback_id(3);
  f.dlc = 8;
  for (int i = 0; i < 40; ++i) {
    ASSERT_TRUE(s.protect_next(f));
    EXPECT_EQ(counter_of(f), i % 16);
  }
  s.set_counter(37);  // tick 37 -> tag 5
  s.protect_next(f);
  EXPECT_EQ(counter_of(f), 5);
}

CanFrame frame_with(uint32_t id, uint8_t counter, uint8_t payload = 0x5A) {
  CanFrame f;
  f.id = id;
  f.dlc = 8;
  for (int i = 2; i < 8; ++i) f.data[i] = static_cast<uint8_t>(payload + i);
  protect(f, counter);
  return f;
}

TEST(Receiver, CounterDeltaRule) {
  const uint32_t id = feedback_id(2);
  Receiver rx(id);
  EXPECT_EQ(rx.check(frame_with(id, 14)), Status::kInitial);
  EXPECT_EQ(rx.check(frame_with(id, 15)), Status::kOk);
  EXPECT_EQ(rx.check(frame_with(id, 0)), Status::kOk);          // wraps at 16
  EXPECT_EQ(rx.check(frame_with(id, 0)), Status::kRepeated);    // delta 0
  EXPECT_EQ(rx.check(frame_with(id, 2)), Status::kOkSomeLost);  // delta 2: one lost
  EXPECT_EQ(rx.counters().lost, 1u);
  EXPECT_EQ(rx.check(frame_with(id, 5)), Status::kWrongSequence);  // delta 3
  EXPECT_EQ(rx.check(frame_with(id, 6)), Status::kResync);         // 1st good frame after it
  EXPECT_EQ(rx.check(frame_with(id, 7)), Status::kResync);         // 2nd: now resynchronised
  EXPECT_EQ(rx.check(frame_with(id, 8)), Status::kOk);
  const Counters& c = rx.counters();
  EXPECT_EQ(c.accepted, 5u);
  EXPECT_EQ(c.repeated, 1u);
  EXPECT_EQ(c.wrong_sequence, 1u);
  EXPECT_EQ(c.resync, 2u);
  EXPECT_EQ(c.checked(), 9u);
  EXPECT_EQ(rx.consecutive_rejections(), 0u);
}

TEST(Receiver, ResyncNeedsConsecutiveGoodFrames) {
  const uint32_t id = setpoint_id(4);
  Receiver rx(id);
  rx.check(frame_with(id, 0));
  EXPECT_EQ(rx.check(frame_with(id, 9)), Status::kWrongSequence);
  EXPECT_EQ(rx.check(frame_with(id, 10)), Status::kResync);
  CanFrame bad = frame_with(id, 11);
  bad.data[5] ^= 0x01;
  EXPECT_EQ(rx.check(bad), Status::kBadCrc);  // breaks the run: two more good frames needed
  EXPECT_EQ(rx.check(frame_with(id, 11)), Status::kResync);
  EXPECT_EQ(rx.check(frame_with(id, 12)), Status::kResync);
  EXPECT_EQ(rx.check(frame_with(id, 13)), Status::kOk);
}

TEST(Receiver, EveryRejectionCountedByKindAndStateUnchangedByForeignFrames) {
  const uint32_t id = feedback_id(1);
  Receiver rx(id);
  EXPECT_EQ(rx.check(frame_with(id, 3)), Status::kInitial);
  EXPECT_EQ(rx.check(frame_with(feedback_id(2), 4)), Status::kWrongId);
  CanFrame ext = frame_with(id, 4);
  ext.extended = true;
  EXPECT_EQ(rx.check(ext), Status::kWrongId);
  CanFrame shortf = frame_with(id, 4);
  shortf.dlc = 7;
  EXPECT_EQ(rx.check(shortf), Status::kWrongDlc);
  CanFrame rtr = frame_with(id, 4);
  rtr.remote = true;
  EXPECT_EQ(rx.check(rtr), Status::kWrongDlc);
  CanFrame bad = frame_with(id, 4);
  bad.data[0] ^= 0x80;
  EXPECT_EQ(rx.check(bad), Status::kBadCrc);
  EXPECT_EQ(rx.consecutive_rejections(), 3u);           // the wrong-ID frames do not count
  EXPECT_EQ(rx.check(frame_with(id, 4)), Status::kOk);  // the reference stayed at 3
  const Counters& c = rx.counters();
  EXPECT_EQ(c.wrong_id, 2u);
  EXPECT_EQ(c.wrong_dlc, 2u);
  EXPECT_EQ(c.bad_crc, 1u);
  EXPECT_EQ(c.accepted, 2u);
  EXPECT_EQ(c.checked(), 7u);
  EXPECT_EQ(rx.consecutive_rejections(), 0u);
  rx.reset();
  EXPECT_EQ(rx.check(frame_with(id, 12)), Status::kInitial);
}

TEST(Receiver, RandomStreamLandsEachFrameInExactlyOneCounter) {
  const uint32_t id = setpoint_id(6);
  Receiver rx(id);
  std::mt19937 rng(11);
  uint8_t c = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    c = static_cast<uint8_t>((c + rng() % 4) % 16);
    CanFrame f = frame_with(id, c, static_cast<uint8_t>(rng()));
    switch (rng() % 6) {
      case 0:
        f.data[1 + rng() % 7] ^= static_cast<uint8_t>(1 + rng() % 255);
        break;
      case 1:
        f.dlc = static_cast<uint8_t>(rng() % 8);
        break;
      case 2:
        f.id = rng() % 0x800;
        break;
      default:
        break;
    }
    const Status s = rx.check(f);
    EXPECT_EQ(accepted(s), reject_of(s) == Reject::kNone);
  }
  EXPECT_EQ(rx.counters().checked(), static_cast<uint64_t>(n));
  EXPECT_GT(rx.counters().accepted, 0u);
  EXPECT_GT(rx.counters().bad_crc, 0u);
}

}  // namespace
