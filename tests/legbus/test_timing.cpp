// The leg bus's timing model against hand-computed numbers (docs/legbus.md, "Timing model").
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "asv/legbus/timing.hpp"

using namespace asv::legbus::timing;

namespace {

constexpr double kUs = 1e-6;

Stream stream(const char* name, uint32_t id, int dlc, double period, double jitter, double deadline) {
  Stream s;
  s.name = name;
  s.id = id;
  s.dlc = dlc;
  s.period = period;
  s.jitter = jitter;
  s.deadline = deadline;
  return s;
}

std::map<std::string, FrameRow> rows(const Bus& b) {
  std::map<std::string, FrameRow> m;
  for (const FrameRow& f : b.frames) m[f.stream.name] = f;
  return m;
}

Config config(Topology t, double bitrate, double rate) {
  Config c;
  c.topology = t;
  c.bitrate = bitrate;
  c.tick_rate = rate;
  return c;
}

// Two frames at 1 Mbit/s (1 us per bit; 135 bits each): A (id 0x10, T 200 us), B (id 0x20, T 450 us).
// B's busy period: 135 -> 270 -> 405 -> 540 -> 675 -> 810 -> 945 -> 1080 -> 1215 -> 1350 -> 1350 us
// (ceil(t/200) 135 + ceil(t/450) 135), so Q = ceil(1350/450) = 3 instances:
//   q=0: w = 135, R = 135 + 135 = 270; q=1: w = 540, R = 540 - 450 + 135 = 225; q=2: w = 945, R = 180.
// A: B = 135 (blocked by B), busy period 135 -> 270 -> 405 -> 540 -> 540, Q = 3, R = max(270, 205, 140) = 270.
TEST(ResponseTimes, BusyPeriodWithSeveralInstances) {
  std::vector<Stream> s = {stream("B", 0x20, 8, 450 * kUs, 0, 450 * kUs),
                           stream("A", 0x10, 8, 200 * kUs, 0, 200 * kUs)};
  const auto r = response_times(s, 1e6);
  EXPECT_EQ(r[0].bits, 135);
  EXPECT_NEAR(r[0].C, 135 * kUs, 1e-12);
  EXPECT_NEAR(r[0].B, 0, 1e-12);
  EXPECT_NEAR(r[0].busy_period, 1350 * kUs, 1e-9);
  EXPECT_EQ(r[0].instances, 3);
  EXPECT_NEAR(r[0].R, 270 * kUs, 1e-9);
  EXPECT_TRUE(r[0].meets_deadline);
  EXPECT_NEAR(r[1].B, 135 * kUs, 1e-12);
  EXPECT_NEAR(r[1].busy_period, 540 * kUs, 1e-9);
  EXPECT_EQ(r[1].instances, 3);
  EXPECT_NEAR(r[1].R, 270 * kUs, 1e-9);
  EXPECT_NEAR(bus_load(s, 1e6), 135.0 / 450 + 135.0 / 200, 1e-12);
}

TEST(ResponseTimes, JitterAndOverload) {
  // A (id 0x10, 135 us, T 1000 us, jitter 950 us), B (id 0x20, DLC 0: 55 us, T 1000 us).
  // A: blocked by B (55), busy period 135 -> 325 -> 325 us, Q = ceil((325 + 950) / 1000) = 2;
  //    q=0: R = 950 + 55 + 135 = 1140 us (> D 1000 us); q=1: w = 190, R = 950 + 190 - 1000 + 135 = 275.
  // B: A's jitter lets two of its instances in: w = ceil((w + 950 + 1) / 1000) 135: 0 -> 135 -> 270 -> 270, R = 325.
  std::vector<Stream> s = {stream("A", 0x10, 8, 1000 * kUs, 950 * kUs, 1000 * kUs),
                           stream("B", 0x20, 0, 1000 * kUs, 0, 1000 * kUs)};
  auto r = response_times(s, 1e6);
  EXPECT_EQ(r[0].instances, 2);
  EXPECT_NEAR(r[0].R, 1140 * kUs, 1e-9);
  EXPECT_FALSE(r[0].meets_deadline);
  EXPECT_NEAR(r[1].R, 325 * kUs, 1e-9);
  EXPECT_TRUE(r[1].meets_deadline);
  s = {stream("A", 0x10, 8, 100 * kUs, 0, 100 * kUs), stream("B", 0x20, 8, 1000 * kUs, 0, 1000 * kUs)};
  r = response_times(s, 1e6);
  EXPECT_TRUE(std::isinf(r[0].R));  // 135 us every 100 us: the level never idles
  EXPECT_FALSE(r[0].meets_deadline);
  EXPECT_TRUE(std::isinf(r[1].R));
}

TEST(Timing, SharedBusAt100HzIsAccepted) {
  const Report rep = analyse(config(Topology::kShared, 1e6, 100));
  ASSERT_TRUE(rep.accepted) << rep.refusal;
  ASSERT_EQ(rep.buses.size(), 1u);
  const Bus& b = rep.buses[0];
  EXPECT_EQ(b.frames.size(), 1u + 6 * 5);
  // per 10 ms: SYNC 55 + 6 x (135 + 135) bits; per 100 ms: 6 x 135 (load) + 12 x 65 (heartbeats)
  EXPECT_NEAR(b.load, (55 + 12 * 135) / 0.01e6 + (6 * 135 + 12 * 65) / 0.1e6, 1e-12);
  EXPECT_NEAR(b.load, 0.1834, 1e-12);
  auto m = rows(b);
  // Setpoint_6: blocked by a load frame (135), behind SYNC (55), six feedbacks (810) and five setpoints (675)
  EXPECT_NEAR(m["Setpoint_6"].response.R, (135 + 55 + 810 + 675 + 135) * kUs, 1e-9);
  EXPECT_NEAR(m["Setpoint_6"].stream.deadline, 5e-3, 1e-15);
  // SYNC: blocked by one 8-byte frame, then its own 55 bits
  EXPECT_NEAR(m["SYNC"].response.R, 190 * kUs, 1e-9);
  // the lowest priority frame: no blocking, every other frame once: 55 + 18 x 135 + 11 x 65 + its 65
  EXPECT_NEAR(m["Heartbeat_LegController6"].response.B, 0, 1e-12);
  EXPECT_NEAR(m["Heartbeat_LegController6"].response.R, (55 + 18 * 135 + 11 * 65 + 65) * kUs, 1e-9);
  EXPECT_EQ(b.frames.front().stream.name, "SYNC");
  EXPECT_EQ(b.frames.back().stream.name, "Heartbeat_LegController6");
  // at 500 kbit/s every figure doubles and the bus is still accepted
  const Report slow = analyse(config(Topology::kShared, 500e3, 100));
  EXPECT_TRUE(slow.accepted) << slow.refusal;
  EXPECT_NEAR(slow.buses[0].load, 0.3668, 1e-12);
  EXPECT_NEAR(rows(slow.buses[0])["Setpoint_6"].response.R, 2 * 1810 * kUs, 1e-9);
}

TEST(Timing, SharedBusAt1kHzIsRefusedWithTheFigures) {
  const Report rep = analyse(config(Topology::kShared, 1e6, 1000));
  EXPECT_FALSE(rep.accepted);
  // 1675 bits per 1 ms tick, plus the 100 ms frames: 169.09 %
  EXPECT_NEAR(rep.buses[0].load, 1.6909, 1e-12);
  EXPECT_NE(rep.refusal.find("bus shared: load 169.1 % > 70 %"), std::string::npos) << rep.refusal;
  EXPECT_NE(rep.refusal.find("1 Mbit/s, 1000 Hz tick"), std::string::npos) << rep.refusal;
  // Feedback_3: blocked 135, behind SYNC and two feedbacks (55 + 270), its own 135: 595 us of 500 us
  EXPECT_NE(rep.refusal.find("Feedback_3 (0x183) worst-case response 595 us > deadline 500 us (tick end)"),
            std::string::npos)
      << rep.refusal;
  EXPECT_NE(rep.refusal.find("24 more frames miss their deadline"), std::string::npos) << rep.refusal;
}

TEST(Timing, PerLegBusAt1kHzIsAcceptedAt1MbitAndRefusedAt500k) {
  const Report rep = analyse(config(Topology::kPerLeg, 1e6, 1000));
  ASSERT_TRUE(rep.accepted) << rep.refusal;
  ASSERT_EQ(rep.buses.size(), 6u);
  for (int leg = 1; leg <= 6; ++leg) {
    const Bus& b = rep.buses[leg - 1];
    EXPECT_EQ(b.name, "leg" + std::to_string(leg));
    EXPECT_EQ(b.frames.size(), 6u);
    // per 1 ms: 55 + 135 + 135 bits; per 100 ms: 135 + 2 x 65
    EXPECT_NEAR(b.load, 0.32765, 1e-12);
    auto m = rows(b);
    const std::string n = std::to_string(leg);
    EXPECT_NEAR(m["SYNC"].response.R, (135 + 55) * kUs, 1e-9);
    EXPECT_NEAR(m["Feedback_" + n].response.R, (135 + 55 + 135) * kUs, 1e-9);
    EXPECT_NEAR(m["Setpoint_" + n].response.R, (135 + 55 + 135 + 135) * kUs, 1e-9);  // 460 us <= 500 us
    EXPECT_NEAR(m["Load_" + n].response.R, (65 + 55 + 135 + 135 + 135) * kUs, 1e-9);
    EXPECT_NEAR(m["Setpoint_" + n].stream.deadline, 500 * kUs, 1e-15);
    EXPECT_NEAR(m["Feedback_" + n].stream.deadline, 500 * kUs, 1e-15);
    EXPECT_NEAR(m["Load_" + n].stream.period, 0.1, 1e-12);
  }
  // at 500 kbit/s the load (65.5 %) passes but a setpoint needs 920 us of its 500 us
  const Report slow = analyse(config(Topology::kPerLeg, 500e3, 1000));
  EXPECT_FALSE(slow.accepted);
  EXPECT_NEAR(slow.buses[0].load, 0.6553, 1e-12);
  EXPECT_EQ(slow.refusal.find("load"), std::string::npos) << slow.refusal;
  EXPECT_NE(
      slow.refusal.find("bus leg1: Setpoint_1 (0x201) worst-case response 920 us > deadline 500 us (before SYNC)"),
      std::string::npos)
      << slow.refusal;
}

TEST(Timing, SyncOffsetMovesTheDeadlines) {
  Config c = config(Topology::kPerLeg, 1e6, 1000);
  c.sync_offset = 0.4;  // setpoints get 400 us: 460 us do not fit
  const Report rep = analyse(c);
  EXPECT_FALSE(rep.accepted);
  EXPECT_NE(rep.refusal.find("Setpoint_1 (0x201) worst-case response 460 us > deadline 400 us"), std::string::npos)
      << rep.refusal;
  EXPECT_NEAR(rows(rep.buses[0])["Feedback_1"].stream.deadline, 600 * kUs, 1e-12);
}

TEST(Timing, EventFramesAsSporadicStreams) {
  Config c = config(Topology::kShared, 1e6, 100);
  c.include_events = true;
  Report rep = analyse(c);
  ASSERT_TRUE(rep.accepted) << rep.refusal;
  auto m = rows(rep.buses[0]);
  ASSERT_EQ(rep.buses[0].frames.size(), 31u + 1 + 12);
  EXPECT_EQ(rep.buses[0].frames.front().stream.name, "NMT");
  // NMT: blocked by an 8-byte frame, its own 75 bits (DLC 2)
  EXPECT_NEAR(m["NMT"].response.R, (135 + 75) * kUs, 1e-9);
  // Setpoint_6 now also waits for NMT (75) and twelve EMCY (12 x 135): 1810 + 75 + 1620 = 3505 us of 5000 us
  EXPECT_NEAR(m["Setpoint_6"].response.R, 3505 * kUs, 1e-9);
  EXPECT_NEAR(rep.buses[0].load, 0.1834 + (75 + 12 * 135) / 0.1e6, 1e-12);
  // on a per-leg bus at 1 kHz one EMCY in the setpoint window makes the setpoint late: 460 + 75 + 2 x 135 > 500 us
  c = config(Topology::kPerLeg, 1e6, 1000);
  c.include_events = true;
  rep = analyse(c);
  EXPECT_FALSE(rep.accepted);
  EXPECT_NEAR(rows(rep.buses[0])["Setpoint_1"].response.R, (460 + 75 + 270) * kUs, 1e-9);
  EXPECT_NE(rep.refusal.find("with NMT and EMCY"), std::string::npos) << rep.refusal;
}

TEST(Timing, ParsingAndValidation) {
  double b = 0;
  std::string err;
  EXPECT_TRUE(parse_bitrate("500k", b, err));
  EXPECT_EQ(b, 500e3);
  EXPECT_TRUE(parse_bitrate("1M", b, err));
  EXPECT_EQ(b, 1e6);
  EXPECT_TRUE(parse_bitrate("250000", b, err));
  EXPECT_FALSE(parse_bitrate("2M", b, err));
  EXPECT_NE(err.find("'2M'"), std::string::npos);
  EXPECT_FALSE(parse_bitrate("fast", b, err));
  Topology t;
  EXPECT_TRUE(parse_topology("per-leg", t, err));
  EXPECT_EQ(t, Topology::kPerLeg);
  EXPECT_FALSE(parse_topology("ring", t, err));
  EXPECT_NE(err.find("'ring'"), std::string::npos);
  Config c;
  c.sync_offset = 1.0;
  EXPECT_NE(validate(c).find("SYNC offset"), std::string::npos);
  EXPECT_FALSE(analyse(c).accepted);
  EXPECT_EQ(format_bitrate(500e3), "500 kbit/s");
  EXPECT_EQ(format_bitrate(1e6), "1 Mbit/s");
}

TEST(Timing, TableListsEveryFrame) {
  const std::string t = format_table(analyse(config(Topology::kShared, 1e6, 100)));
  EXPECT_NE(t.find("bus shared: load 18.34 % (limit 70 %), accepted"), std::string::npos) << t;
  EXPECT_NE(t.find("Setpoint_6"), std::string::npos);
  EXPECT_NE(t.find("1810.0"), std::string::npos);
}

}  // namespace
