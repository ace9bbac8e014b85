// Every parser of the frame layer on 100,000 random frames (any identifier, 11- or 29-bit, remote or not, any DLC
// byte including the impossible 9..255): nothing crashes or reads past the data, each frame gets exactly one
// outcome, and the E2E receivers' counters sum to the frames they checked (docs/legbus.md).
#include <gtest/gtest.h>

#include <random>

#include "asv/legbus/canopen.hpp"
#include "asv/legbus/codec.hpp"
#include "asv/legbus/e2e.hpp"

using namespace asv::legbus;

namespace {

TEST(Fuzz, RandomFramesEachGetExactlyOneOutcome) {
  std::mt19937_64 rng(2026);
  std::vector<e2e::Receiver> rx;
  for (int leg = 1; leg <= kLegs; ++leg) {
    rx.emplace_back(feedback_id(leg));
    rx.emplace_back(setpoint_id(leg));
  }
  const int n = 100000;
  int known = 0, parsed_ok = 0, rejected = 0;
  for (int i = 0; i < n; ++i) {
    CanFrame f;
    const uint64_t r = rng();
    f.extended = (r & 0xF) == 0;
    // mostly identifiers of the leg bus, so that the strict parsers see their own frames malformed
    const uint32_t ids[] = {kNmtId,         kSyncId,    emcy_id(3),      emcy_id(0x14),     feedback_id(2),
                            setpoint_id(5), load_id(6), heartbeat_id(1), heartbeat_id(0x16)};
    f.id = (r >> 4) % 3 == 0 ? static_cast<uint32_t>(rng() & kExtendedIdMask) : ids[(r >> 8) % 9];
    f.remote = ((r >> 16) & 0x1F) == 0;
    f.dlc = ((r >> 24) & 3) == 0 ? static_cast<uint8_t>(rng()) : static_cast<uint8_t>((r >> 32) % 9);
    for (auto& b : f.data) b = static_cast<uint8_t>(rng());
    if ((r >> 40) % 4 == 0 && f.dlc == 8 && e2e::is_protected(f.id)) e2e::protect(f, static_cast<uint8_t>(rng() % 16));
    const FrameInfo info = classify(f);
    bool ok = false;
    switch (info.kind) {
      case FrameKind::kNmt:
        ok = parse_nmt(f).ok();
        break;
      case FrameKind::kSync:
        ok = parse_sync(f).ok();
        break;
      case FrameKind::kEmcy:
        ok = parse_emcy(f).ok();
        break;
      case FrameKind::kHeartbeat:
        ok = parse_heartbeat(f).ok();
        break;
      case FrameKind::kFeedback:
        ok = decode_feedback(f).ok();
        break;
      case FrameKind::kSetpoint:
        ok = decode_setpoint(f).ok();
        break;
      case FrameKind::kLoad:
        ok = decode_load(f).ok();
        break;
      case FrameKind::kUnknown:
        break;
    }
    if (info.kind != FrameKind::kUnknown) {
      ++known;
      ok ? ++parsed_ok : ++rejected;
    } else {
      // an unknown identifier is refused by every parser
      EXPECT_FALSE(parse_nmt(f).ok() || parse_sync(f).ok() || parse_emcy(f).ok() || parse_heartbeat(f).ok() ||
                   decode_setpoint(f).ok() || decode_feedback(f).ok() || decode_load(f).ok());
    }
    (void)describe(f);
    (void)e2e::profile2_crc(f, 0);
    for (auto& x : rx) x.check(f);
  }
  EXPECT_EQ(parsed_ok + rejected, known);
  EXPECT_GT(parsed_ok, 1000);
  EXPECT_GT(rejected, 1000);
  uint64_t accepted = 0;
  for (const auto& x : rx) {
    EXPECT_EQ(x.counters().checked(), static_cast<uint64_t>(n));
    accepted += x.counters().accepted;
  }
  EXPECT_GT(accepted, 0u);
}

}  // namespace
