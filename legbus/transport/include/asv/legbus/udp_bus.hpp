// The udp leg bus: python-can's udp_multicast wire format (udp_wire.hpp) on an IPv4 multicast
// group, one UDP port per virtual bus, ttl 0 by default, only inside a private network namespace
// (docs/legbus-transports.md "udp").
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <deque>
#include <vector>

#include "asv/legbus/bus.hpp"
#include "asv/legbus/udp_wire.hpp"

namespace asv::legbus {

// Empty when this process may put the bus on the network it is in, else why not: its network
// namespace is the host's (that of pid 1), or the route to the group leaves through a device that
// is neither loopback nor a veth pair (./asv up --boards 2), or there is no route to the group.
std::string private_network_problem(const BusSpec& spec);

// The two sockets of one group: receive datagrams sent to GROUP:rx_port, send to GROUP:tx_port.
class UdpSockets {
 public:
  // Throws std::runtime_error naming the group, the port and the failing call.
  UdpSockets(const std::string& group, uint16_t rx_port, uint16_t tx_port, int ttl, int receive_buffer);
  ~UdpSockets();
  UdpSockets(const UdpSockets&) = delete;
  UdpSockets& operator=(const UdpSockets&) = delete;

  // Sends one datagram without blocking; on failure `why` says why.
  bool send(const uint8_t* data, std::size_t size, Refuse& why);
  struct Datagram {
    std::size_t size = 0;    // bytes read into buffer() (kMaxDatagram at most)
    bool truncated = false;  // the datagram was longer than kMaxDatagram
    double time = 0;         // the kernel's receive time, CLOCK_REALTIME [s]
  };
  // Reads one datagram without blocking: 1 read, 0 none waiting, -1 a socket error.
  int read(Datagram& d);
  const uint8_t* buffer() const { return buf_.data(); }
  // Datagrams the kernel dropped on a full receive buffer since the socket opened (SO_RXQ_OVFL,
  // as of the last datagram read).
  uint64_t kernel_drops() const { return drops_; }
  bool wait(double timeout);
  int rx_fd() const { return rx_; }
  int effective_receive_buffer() const;

 private:
  int rx_ = -1, tx_ = -1;
  std::vector<uint8_t> buf_;
  uint64_t drops_ = 0;
};

// Frames from the sockets, strict: anything that is not a valid frame map is counted by reason
// (BusCounters::rejected) and dropped. This endpoint's own frames, heard back through the multicast
// loop (directly or through the arbiter, which keeps their timestamp), are counted as `own`.
class UdpBus final : public Bus {
 public:
  // Throws std::runtime_error when private_network_problem() is not empty or a socket call fails.
  UdpBus(const BusSpec& spec, const BusOptions& options = {});
  bool send(const CanFrame& frame) override;
  // Sends with the given timestamp [s] (the arbiter forwards a frame's release time this way).
  bool send_at(const CanFrame& frame, double timestamp);
  std::size_t receive(std::vector<Delivery>& out, std::size_t max = SIZE_MAX) override;
  bool wait(double timeout) override { return sockets_.wait(timeout); }
  int fd() const override { return sockets_.rx_fd(); }
  int effective_receive_buffer() const { return sockets_.effective_receive_buffer(); }

 private:
  static uint64_t key(const CanFrame& f, double timestamp);
  UdpSockets sockets_;
  std::vector<uint8_t> out_;
  // what this endpoint sent recently, to recognise it when it comes back (bounded)
  static constexpr std::size_t kRememberSent = 4096;
  std::deque<uint64_t> sent_order_;
  std::unordered_map<uint64_t, uint32_t> sent_;
};

// CLOCK_REALTIME [s], the clock of python-can's timestamps.
double wall_time();

}  // namespace asv::legbus
