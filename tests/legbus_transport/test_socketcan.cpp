// Raw SocketCAN (legbus/transport/include/asv/legbus/socketcan_bus.hpp): the packing into the
// kernel's struct can_frame without a socket; the socket itself where the kernel has AF_CAN and
// an interface vcan0 (docs/legbus-transports.md gives the manual check with candump).
#include <gtest/gtest.h>

#include "asv/legbus/socketcan_bus.hpp"

using namespace asv::legbus;

#ifdef ASV_LEGBUS_HAVE_SOCKETCAN
TEST(SocketCan, PacksIntoTheKernelsFrame) {
  CanFrame f;
  f.id = 0x181;
  f.dlc = 3;
  f.data = {0xDE, 0xAD, 0xBE, 0, 0, 0, 0, 0};
  can_frame k = to_kernel(f);
  EXPECT_EQ(k.can_id, 0x181u);
  EXPECT_EQ(k.len, 3);
  EXPECT_EQ(k.data[0], 0xDE);
  EXPECT_EQ(k.data[2], 0xBE);
  CanFrame back;
  ASSERT_FALSE(from_kernel(k, back));
  EXPECT_EQ(back, f);

  CanFrame e;
  e.id = 0x1F334455;
  e.extended = true;
  e.remote = true;
  e.dlc = 8;
  k = to_kernel(e);
  EXPECT_EQ(k.can_id, 0x1F334455u | CAN_EFF_FLAG | CAN_RTR_FLAG);
  EXPECT_EQ(k.len, 8);
  ASSERT_FALSE(from_kernel(k, back));
  EXPECT_EQ(back, e);

  can_frame err{};
  err.can_id = CAN_ERR_FLAG | 0x4;
  EXPECT_EQ(from_kernel(err, back), WireReject::Unsupported);
  can_frame longer{};
  longer.can_id = 0x100;
  longer.len = 9;
  EXPECT_EQ(from_kernel(longer, back), WireReject::BadValue);
  can_frame wide{};
  wide.can_id = 0x800;  // no CAN_EFF_FLAG: more than 11 bits
  EXPECT_EQ(from_kernel(wide, back), WireReject::BadValue);
}
#endif

TEST(SocketCan, OpenOrSayWhyNot) {
  const std::string why = socketcan_unavailable();
  if (!why.empty()) {
    // the request fails with the same reason, naming the bus
    try {
      open_bus(parse_bus_spec("socketcan:vcan0"));
      ADD_FAILURE() << "opened socketcan:vcan0 although: " << why;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("socketcan:vcan0"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
    GTEST_SKIP() << "no SocketCAN here: " << why;
  }
  std::unique_ptr<Bus> a, b;
  try {
    a = open_bus(parse_bus_spec("socketcan:vcan0"));
    b = open_bus(parse_bus_spec("socketcan:vcan0"));
  } catch (const std::runtime_error& e) {
    GTEST_SKIP() << "AF_CAN works but vcan0 does not: " << e.what();
  }
  CanFrame f;
  f.id = 0x123;
  f.dlc = 2;
  f.data[0] = 0x11;
  ASSERT_TRUE(a->send(f));
  ASSERT_TRUE(b->wait(1.0));
  std::vector<Delivery> got;
  ASSERT_EQ(b->receive(got), 1u);
  EXPECT_EQ(got[0].frame, f);
}
