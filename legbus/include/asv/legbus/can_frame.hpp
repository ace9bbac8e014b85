// A classic CAN 2.0 frame, the unit every part of the leg bus exchanges (docs/legbus.md).
#pragma once

#include <array>
#include <cstdint>

namespace asv::legbus {

inline constexpr uint32_t kStandardIdMask = 0x7FF;       // 11-bit identifier
inline constexpr uint32_t kExtendedIdMask = 0x1FFFFFFF;  // 29-bit identifier
inline constexpr uint8_t kMaxDataBytes = 8;              // classic CAN (no CAN FD on the leg bus)

struct CanFrame {
  uint32_t id = 0;        // arbitration identifier, within kStandardIdMask or kExtendedIdMask
  bool extended = false;  // 29-bit identifier
  bool remote = false;    // remote transmission request (no data)
  uint8_t dlc = 0;        // number of data bytes, 0..8
  std::array<uint8_t, kMaxDataBytes> data{};

  bool operator==(const CanFrame& o) const {
    return id == o.id && extended == o.extended && remote == o.remote && dlc == o.dlc && data == o.data;
  }
  bool operator!=(const CanFrame& o) const { return !(*this == o); }
};

}  // namespace asv::legbus
