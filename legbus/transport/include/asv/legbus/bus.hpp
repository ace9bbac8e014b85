// One interface for every leg bus (docs/legbus-transports.md): send a frame, take what has arrived
// with its delivery time, count what happened. Implementations: InprocBus endpoints (inproc_bus.hpp),
// UdpBus (python-can's udp_multicast wire format, udp_bus.hpp), SocketCanBus (socketcan_bus.hpp);
// open_bus() picks one from a bus spec (bus_spec.hpp).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "asv/legbus/bus_spec.hpp"
#include "asv/legbus/can_frame.hpp"

namespace asv::legbus {

// Why a received datagram (or SocketCAN frame) was not a frame; each one lands in exactly one.
enum class WireReject : uint8_t {
  Oversize,     // longer than kMaxDatagram bytes
  Malformed,    // not exactly one well-formed msgpack object (truncated, invalid, trailing bytes, bad UTF-8)
  NotAMap,      // one msgpack object, but not a map
  BadKey,       // a key that is not one of python-can's eleven, or one given twice
  MissingKey,   // one of the eleven keys absent
  BadType,      // a field of the wrong msgpack type
  BadValue,     // a field out of range: id, dlc vs data, negative or non-finite timestamp, FD-only bits
  Unsupported,  // a valid python-can message the classic leg bus does not carry: CAN FD or an error frame
};
inline constexpr std::size_t kWireRejectKinds = 8;
const char* wire_reject_name(WireReject r);  // "oversize", "malformed", ...

// Why send() refused a frame.
enum class Refuse : uint8_t {
  Invalid,    // identifier beyond its 11 or 29 bits, or dlc > 8
  QueueFull,  // the bus's (or the kernel's) send queue is full
  Io,         // the socket reported an error
};
inline constexpr std::size_t kRefuseKinds = 3;
const char* refuse_name(Refuse r);  // "invalid", "queue_full", "io"

struct BusCounters {
  uint64_t sent = 0;          // frames handed to the medium
  uint64_t received = 0;      // valid frames taken from the medium
  uint64_t own = 0;           // this endpoint's own frames heard back (multicast loop), not delivered
  uint64_t kernel_drops = 0;  // datagrams the kernel dropped on a full receive buffer (SO_RXQ_OVFL)
  std::array<uint64_t, kWireRejectKinds> rejected{};
  std::array<uint64_t, kRefuseKinds> refused{};
  uint64_t rejected_total() const;
  uint64_t refused_total() const;
  // Datagrams that reached this endpoint's socket: received + own + rejected (kernel drops apart).
  uint64_t arrived() const { return received + own + rejected_total(); }
  // {"sent":..,"received":..,"own":..,"kernel_drops":..,"rejected":{"oversize":..,...},"refused":{...}}
  std::string to_json() const;
};

struct Delivery {
  CanFrame frame;
  double time = 0;  // delivery [s]: simulated time (inproc), the kernel's receive time CLOCK_REALTIME (udp, socketcan)
  double sent_time = 0;  // release [s]: simulated (inproc); the datagram's timestamp, the sender's CLOCK_REALTIME
                         // (udp); NaN when unknown (socketcan)
};

class Bus {
 public:
  virtual ~Bus() = default;
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  // Puts a frame on the bus (inproc: queues it for arbitration at the bus's current time). False
  // when refused (counted by reason in counters().refused).
  virtual bool send(const CanFrame& frame) = 0;
  // Appends what has arrived (at most `max` frames), without blocking; returns how many.
  virtual std::size_t receive(std::vector<Delivery>& out, std::size_t max = SIZE_MAX) = 0;
  // Blocks up to `timeout` s until receive() may have something (inproc: never blocks). True if so.
  virtual bool wait(double timeout) = 0;
  // A descriptor to poll for input (-1: none, inproc).
  virtual int fd() const { return -1; }
  const BusCounters& counters() const { return counters_; }
  const BusSpec& spec() const { return spec_; }

 protected:
  explicit Bus(BusSpec spec) : spec_(std::move(spec)) {}
  BusSpec spec_;
  BusCounters counters_;
};

// False when the frame cannot be sent: an identifier beyond its 11 or 29 bits, or dlc > 8.
bool valid_frame(const CanFrame& f);

// The frame's place in CAN arbitration, lower wins: the base (first 11) identifier bits, then RTR or
// SRR and IDE (a standard frame beats an extended one with the same base identifier), the 18
// extended bits, the extended frame's RTR (a data frame beats a remote one with its identifier).
uint64_t arbitration_key(const CanFrame& f);

struct BusOptions {
  int receive_buffer = 2 * 1024 * 1024;  // udp, socketcan: SO_RCVBUF [bytes] (the kernel caps it at rmem_max)
};

// A udp or socketcan bus from its spec. Throws BusSpecError when the spec names inproc (whose
// endpoints come from InprocBus::attach()), std::runtime_error when the bus cannot be opened
// (udp outside a private network namespace, no AF_CAN, no such interface), with the reason.
std::unique_ptr<Bus> open_bus(const BusSpec& spec, const BusOptions& options = {});

}  // namespace asv::legbus
