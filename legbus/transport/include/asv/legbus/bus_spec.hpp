// The bus spec string that names a leg bus (docs/legbus-transports.md), parsed in one place:
//   inproc                            the deterministic in-process bus of asv_sim and the unit tests
//   udp                               python-can's udp_multicast wire format on the default group and port
//   udp:GROUP:PORT[?OPTIONS]          ... on an IPv4 multicast GROUP and UDP PORT (one port per virtual bus)
//       options, joined by '&':  ttl=0|1        IP multicast TTL (default 0: the datagrams never leave the host)
//                                arbiter[=PORT] nodes send to the arbiter's input port (default PORT + 16),
//                                               the arbiter puts the frames on GROUP:PORT at the bitrate
//   socketcan:IFACE                   raw SocketCAN on a Linux CAN interface (vcan0, can0)
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace asv::legbus {

// A project group (not python-can's default 239.74.163.2:43113, not LCM's 239.255.76.67:7667).
inline constexpr const char* kDefaultUdpGroup = "239.255.65.86";
inline constexpr uint16_t kDefaultUdpPort = 47300;
// The arbiter's input is the same group on PORT + this offset: six per-leg buses on PORT .. PORT + 5
// have their arbiters on PORT + 16 .. PORT + 21 (two groups on one port would hear each other).
inline constexpr uint16_t kArbiterPortOffset = 16;

// What the error of every malformed spec ends with.
inline constexpr const char* kAcceptedSpecs =
    "accepted: inproc, udp, udp:GROUP:PORT[?ttl=0|1&arbiter[=PORT]] (GROUP an IPv4 multicast address, PORT "
    "1024..65535), socketcan:IFACE";

class BusSpecError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct BusSpec {
  enum class Kind { Inproc, Udp, SocketCan };
  Kind kind = Kind::Inproc;
  // udp
  std::string group = kDefaultUdpGroup;
  uint16_t port = kDefaultUdpPort;
  int ttl = 0;
  std::optional<uint16_t> arbiter_port;  // set: send to the arbiter there, receive from GROUP:PORT
  // socketcan
  std::string iface;

  // The full spec, every default spelled out ("udp:239.255.65.86:47300"), parseable again.
  std::string canonical() const;
  // The port frames are sent to: the arbiter's input when there is one, else the bus port.
  uint16_t send_port() const { return arbiter_port ? *arbiter_port : port; }
};

// Throws BusSpecError naming the spec, the part that is wrong and what is accepted.
BusSpec parse_bus_spec(const std::string& text);

// A bitrate: "1M", "500k", "125000" (bit/s, 10 kbit/s .. 1 Mbit/s, classic CAN). Throws BusSpecError.
double parse_bitrate(const std::string& text);

}  // namespace asv::legbus
