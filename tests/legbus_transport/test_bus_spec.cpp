// The bus spec parser (legbus/transport/include/asv/legbus/bus_spec.hpp, docs/legbus-transports.md).
#include <gtest/gtest.h>

#include "asv/legbus/bus_spec.hpp"

using namespace asv::legbus;

namespace {
// The error text of parse_bus_spec(text), "" when it parses.
std::string error_of(const std::string& text) {
  try {
    parse_bus_spec(text);
  } catch (const BusSpecError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(BusSpec, ParsesEveryKindAndRoundTrips) {
  const BusSpec in = parse_bus_spec("inproc");
  EXPECT_EQ(in.kind, BusSpec::Kind::Inproc);
  EXPECT_EQ(in.canonical(), "inproc");

  const BusSpec u = parse_bus_spec("udp");
  EXPECT_EQ(u.kind, BusSpec::Kind::Udp);
  EXPECT_EQ(u.group, "239.255.65.86");
  EXPECT_EQ(u.port, 47300);
  EXPECT_EQ(u.ttl, 0);
  EXPECT_FALSE(u.arbiter_port);
  EXPECT_EQ(u.canonical(), "udp:239.255.65.86:47300");

  const BusSpec g = parse_bus_spec("udp:239.1.2.3:50000?arbiter");
  EXPECT_EQ(g.group, "239.1.2.3");
  EXPECT_EQ(g.port, 50000);
  ASSERT_TRUE(g.arbiter_port);
  EXPECT_EQ(*g.arbiter_port, 50016);
  EXPECT_EQ(g.send_port(), 50016);
  EXPECT_EQ(g.canonical(), "udp:239.1.2.3:50000?arbiter=50016");

  const BusSpec t = parse_bus_spec("udp:239.1.2.3:50000?ttl=1&arbiter=50100");
  EXPECT_EQ(t.ttl, 1);
  EXPECT_EQ(*t.arbiter_port, 50100);
  EXPECT_EQ(t.canonical(), "udp:239.1.2.3:50000?ttl=1&arbiter=50100");
  for (const BusSpec& s : {in, u, g, t}) EXPECT_EQ(parse_bus_spec(s.canonical()).canonical(), s.canonical());

  const BusSpec c = parse_bus_spec("socketcan:vcan0");
  EXPECT_EQ(c.kind, BusSpec::Kind::SocketCan);
  EXPECT_EQ(c.iface, "vcan0");
  EXPECT_EQ(c.canonical(), "socketcan:vcan0");
}

TEST(BusSpec, ErrorsNameTheSpecThePartAndWhatIsAccepted) {
  struct Case {
    std::string spec, says;
  };
  const Case cases[] = {
      {"", "empty"},
      {"tcp:1.2.3.4:5", "unknown kind \"tcp\""},
      {"inproc:x", "inproc takes no address"},
      {"udp:239.1.2.3", "needs both GROUP and PORT"},
      {"udp:10.0.0.1:50000", "GROUP 10.0.0.1 is not an IPv4 multicast address"},
      {"udp:224.0.0.5:50000", "reserved for routing protocols"},
      {"udp:ff15::1:50000", "IPv6 groups are not supported"},
      {"udp:239.1.2:50000", "not a dotted IPv4 address"},
      {"udp:239.1.2.3:80", "PORT 80 is outside 1024..65535"},
      {"udp:239.1.2.3:70000", "PORT 70000 is outside 1024..65535"},
      {"udp:239.1.2.3:5x000", "PORT \"5x000\" is not a number"},
      {"udp:239.74.163.2:50000", "python-can's default group"},
      {"udp:239.1.2.3:43113", "python-can's default group 239.74.163.2 / port 43113"},
      {"udp:239.255.76.67:7667", "LCM's default group and port"},
      {"udp:239.1.2.3:50000?ttl=2", "ttl=2: accepted are ttl=0"},
      {"udp:239.1.2.3:50000?ttl=0&ttl=0", "option ttl given twice"},
      {"udp:239.1.2.3:50000?loop=1", "unknown option \"loop=1\""},
      {"udp:239.1.2.3:50000?", "'?' without options"},
      {"udp:239.1.2.3:50000?arbiter=50000", "must differ from the bus port"},
      {"udp:239.1.2.3:65530?arbiter", "exceeds 65535"},
      {"udpx", "udp is followed by ':GROUP:PORT' or nothing"},
      {"socketcan", "socketcan needs an interface"},
      {"socketcan:", "socketcan needs an interface"},
      {"socketcan:vcan0;rm", "may hold only letters"},
      {"socketcan:a234567890123456", "longer than 15 characters"},
      {"udp 239.1.2.3", "space or control character"},
  };
  for (const Case& c : cases) {
    const std::string e = error_of(c.spec);
    EXPECT_NE(e.find("bus spec \"" + c.spec + "\""), std::string::npos) << c.spec << " -> " << e;
    EXPECT_NE(e.find(c.says), std::string::npos) << c.spec << " -> " << e;
    EXPECT_NE(e.find("accepted: inproc, udp, udp:GROUP:PORT"), std::string::npos) << c.spec << " -> " << e;
  }
}

TEST(BusSpec, Bitrates) {
  EXPECT_EQ(parse_bitrate("1M"), 1e6);
  EXPECT_EQ(parse_bitrate("500k"), 5e5);
  EXPECT_EQ(parse_bitrate("125000"), 125e3);
  EXPECT_EQ(parse_bitrate("250K"), 250e3);
  for (const char* bad : {"", "2M", "5k", "fast", "1G", "-1M", "nan"}) {
    try {
      parse_bitrate(bad);
      ADD_FAILURE() << bad << " parsed";
    } catch (const BusSpecError& e) {
      EXPECT_NE(std::string(e.what()).find("accepted: 10k .. 1M"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(std::string("\"") + bad + "\""), std::string::npos) << e.what();
    }
  }
}
