// The recorder's frame log (docs/legbus.md "The frame log"): a frame given to RecorderNode::log_frame goes into the
// event log on channel CAN_FRAME with its delivery time as the event's timestamp, between the LCM messages in the
// order it came, and is never published; without a log nothing is written.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <lcm/lcm-cpp.hpp>
#include <string>
#include <vector>

#include "asv/can_frame_t.hpp"
#include "asv/heartbeat_t.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/recorder_node.hpp"
#include "asv/transport.hpp"

namespace {

using namespace asv;

TEST(RecorderFrameLog, FramesGoIntoTheLogOnlyWithTheirDeliveryTime) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("asv_frame_log_" + std::to_string(::getpid()) + ".lcm")).string();
  InprocTransport lcm;
  int64_t now = 5000;
  int published_frames = 0;
  MessageCounters counters;
  Subscriptions subs(lcm, counters);
  subs.on_raw("CAN_FRAME", [&](const lcm::ReceiveBuffer*, const std::string&) { ++published_frames; });
  {
    RecorderOptions o;
    o.log_path = path;
    o.acknowledge = false;
    RecorderNode rec(lcm, o, [&] { return now; });
    const uint8_t sp[8] = {0xC8, 0x25, 0xED, 0x9D, 0xE8, 0xEB, 0x83, 0x05};
    ASSERT_TRUE(rec.log_frame(make_can_frame_record("shared", 1000135, 0x201, false, false, 8, sp)));
    heartbeat_t h{};
    set_text(h.name, "leg1");
    publish(lcm, "HEARTBEAT", h);
    lcm.dispatch_all();
    const uint8_t nmt[2] = {0x02, 0x00};
    ASSERT_TRUE(rec.log_frame(make_can_frame_record("leg3", 1000865, 0x000, false, false, 2, nmt)));
    ASSERT_TRUE(rec.log_frame(make_can_frame_record("leg3", 1001000, 0x1ABCDE, true, true, 4, nullptr)));
    EXPECT_EQ(rec.frames_logged(), 3);
    EXPECT_EQ(rec.logged(), 4);
    rec.close();
  }
  EXPECT_EQ(published_frames, 0);

  lcm::LogFile log(path, "r");
  ASSERT_TRUE(log.good());
  std::vector<std::string> channels;
  std::vector<can_frame_t> frames;
  std::vector<int64_t> stamps;
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    channels.push_back(ev->channel);
    if (ev->channel != "CAN_FRAME") continue;
    can_frame_t f;
    ASSERT_EQ(f.decode(ev->data, 0, ev->datalen), ev->datalen);
    frames.push_back(f);
    stamps.push_back(ev->timestamp);
  }
  std::filesystem::remove(path);
  EXPECT_EQ(channels, (std::vector<std::string>{"CAN_FRAME", "HEARTBEAT", "CAN_FRAME", "CAN_FRAME"}));
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(stamps, (std::vector<int64_t>{1000135, 1000865, 1001000}));
  EXPECT_EQ(get_text(frames[0].bus), "shared");
  EXPECT_EQ(frames[0].id, 0x201);
  EXPECT_EQ(frames[0].dlc, 8);
  EXPECT_EQ(frames[0].data[0], 0xC8);
  EXPECT_EQ(frames[0].data[7], 0x05);
  EXPECT_EQ(get_text(frames[1].bus), "leg3");
  EXPECT_EQ(frames[1].dlc, 2);
  EXPECT_EQ(frames[1].data[0], 0x02);
  EXPECT_EQ(frames[1].data[2], 0);  // the rest is 0
  EXPECT_TRUE(frames[2].extended && frames[2].remote);
  EXPECT_EQ(frames[2].id, 0x1ABCDE);
  EXPECT_EQ(frames[2].dlc, 4);  // a remote frame's requested length, no data
  EXPECT_EQ(frames[2].data[0], 0);
}

TEST(RecorderFrameLog, WithoutALogNothingIsWritten) {
  InprocTransport lcm;
  RecorderNode rec(lcm, RecorderOptions{}, [] { return int64_t{0}; });
  const uint8_t d[1] = {0x05};
  EXPECT_FALSE(rec.log_frame(make_can_frame_record("shared", 0, 0x701, false, false, 1, d)));
  EXPECT_EQ(rec.frames_logged(), 0);
}

}  // namespace
