// Raw SocketCAN (docs/legbus-transports.md "socketcan"): compiled where <linux/can.h> exists, used
// when a socket(AF_CAN) probe succeeds at run time. The packing into the kernel's struct can_frame
// is separate from the socket so that it is tested where the kernel has no AF_CAN.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "asv/legbus/bus.hpp"

#if defined(__has_include)
#if __has_include(<linux/can.h>)
#include <linux/can.h>
#define ASV_LEGBUS_HAVE_SOCKETCAN 1
#endif
#endif

namespace asv::legbus {

// Empty when raw SocketCAN can be used here, else why not (not compiled in, or the kernel refuses
// socket(AF_CAN, SOCK_RAW, CAN_RAW): "Address family not supported by protocol").
std::string socketcan_unavailable();

#ifdef ASV_LEGBUS_HAVE_SOCKETCAN
// CanFrame <-> struct can_frame: CAN_EFF_FLAG for 29-bit identifiers, CAN_RTR_FLAG for remote
// frames, len = dlc. to_kernel() expects a valid_frame().
can_frame to_kernel(const CanFrame& f);
// Error frames (CAN_ERR_FLAG) are Unsupported, len > 8 or an identifier beyond its width BadValue.
std::optional<WireReject> from_kernel(const can_frame& k, CanFrame& out);
#endif

// Throws std::runtime_error with socketcan_unavailable()'s reason, or naming the interface and the call that failed.
std::unique_ptr<Bus> open_socketcan(const BusSpec& spec, const BusOptions& options);

}  // namespace asv::legbus
