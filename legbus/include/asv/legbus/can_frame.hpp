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

// Bits a frame with `data_bytes` data bytes occupies on the bus in the worst case of bit stuffing,
// interframe space included (Davis, Burns, Bril, Lukkien 2007, "Controller Area Network (CAN)
// schedulability analysis: refuted, revisited and revised", eq. 1): g + 8n + 13 + floor((g + 8n - 1) / 4),
// g = 34 control bits for an 11-bit identifier, 54 for a 29-bit one. 8 data bytes, 11-bit: 135 bits.
constexpr int worst_case_frame_bits(int data_bytes, bool extended = false) {
  const int g = extended ? 54 : 34;
  return g + 8 * data_bytes + 13 + (g + 8 * data_bytes - 1) / 4;
}
static_assert(worst_case_frame_bits(8) == 135);
static_assert(worst_case_frame_bits(0) == 55);

}  // namespace asv::legbus
