// python-can 4.6's udp_multicast wire format (can/interfaces/udp_multicast/utils.py, pack_message):
// one UDP datagram per frame holding one msgpack map with eleven keys, in this order:
//   timestamp (float 64), arbitration_id (uint), is_extended_id (bool), is_remote_frame (bool),
//   is_error_frame (bool), channel (nil | str | int), dlc (uint, = len(data) except for remote frames),
//   data (bin), is_fd (bool), bitrate_switch (bool), error_state_indicator (bool).
// pack_datagram() writes exactly the bytes python-can writes for the same message (channel None);
// parse_datagram() takes what python-can's receiver would take and classifies the rest by WireReject
// (docs/legbus-transports.md "Wire format").
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "asv/legbus/bus.hpp"

namespace asv::legbus {

// python-can's receive buffer (GeneralPurposeUdpMulticastBus.max_buffer): a longer datagram is cut there.
inline constexpr std::size_t kMaxDatagram = 4096;
// Nesting depth the parser follows inside values before it calls the datagram malformed.
inline constexpr int kMaxMsgpackDepth = 32;

// Appends the datagram of `frame` sent at `timestamp` [s] (python-can: Message.timestamp) to `out`.
void pack_datagram(const CanFrame& frame, double timestamp, std::vector<uint8_t>& out);

struct WireFrame {
  CanFrame frame;
  double timestamp = 0;  // the sender's
};

// The frame in a datagram, or the reason it is none.
struct ParseResult {
  std::optional<WireReject> reject;  // empty: `frame` holds the frame
  WireFrame frame;
};
ParseResult parse_datagram(const uint8_t* data, std::size_t size);

}  // namespace asv::legbus
