// AUTOSAR E2E profile 2 on the leg bus's setpoint and feedback frames (docs/legbus.md, "E2E protection"):
// byte 0 = CRC-8H2F over data bytes 1..7 then the data ID; low nibble of byte 1 = the counter (0..15); the data ID
// comes from a DataIDList of 16 entries per protected frame, indexed by the counter. The table is injective over
// every (protected frame ID, counter), so a frame delivered under another protected ID or with another counter never
// passes the CRC check. The receive state machine follows profile 2's check with MaxDeltaCounter 2 and
// SyncCounter 2.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

#include "asv/legbus/can_frame.hpp"
#include "asv/legbus/canopen.hpp"

namespace asv::legbus::e2e {

inline constexpr int kCounterModulo = 16;
inline constexpr int kMaxDeltaCounter = 2;  // delta 1 or 2 accepted (2 = one frame lost)
inline constexpr int kResyncFrames = 2;     // after a wrong sequence: 2 consecutive in-sequence frames rejected
inline constexpr int kProtectedDlc = 8;
inline constexpr int kProtectedFrames = 2 * kLegs;  // feedback 1..6 and setpoint 1..6

// AUTOSAR Crc_CalculateCRC8H2F: polynomial 0x2F, initial value 0xFF, final XOR 0xFF, no reflection.
// `start` chains calls as AUTOSAR does (pass the previous result to continue a CRC over more bytes).
uint8_t crc8h2f(const uint8_t* data, size_t n, std::optional<uint8_t> start = std::nullopt);

// Is this an 11-bit identifier of a protected frame (feedback 0x181..0x186, setpoint 0x201..0x206)?
bool is_protected(uint32_t frame_id);
// The table slot of a protected frame: feedback of leg n = n - 1, setpoint of leg n = 5 + n; -1 otherwise.
int slot(uint32_t frame_id);
// DataIDList[counter] of a protected frame: 16 * slot + counter (0..191), injective over all of them.
uint8_t data_id(uint32_t frame_id, uint8_t counter);

// Profile 2 CRC of a frame's data (bytes 1..dlc-1, then the data ID); the frame's byte 0 is not read.
uint8_t profile2_crc(const CanFrame& f, uint8_t data_id);
// Writes the counter into the low nibble of byte 1 (keeping its high nibble) and the CRC into byte 0.
// The frame must be a protected frame with DLC 8 (asserted by the caller; returns false and leaves f otherwise).
bool protect(CanFrame& f, uint8_t counter);
inline uint8_t counter_of(const CanFrame& f) { return f.data[1] & 0x0F; }
// Whether a protected frame's byte 0 is the CRC of its data under its own identifier and counter (the check
// Receiver::check makes, without the receiver's sequence state).
inline bool crc_ok(const CanFrame& f) { return f.data[0] == profile2_crc(f, data_id(f.id, counter_of(f))); }
// The tick tag of tick k: the E2E counter that the setpoint and the feedback of tick k carry (k mod 16, >= 0).
inline uint8_t tick_tag(int64_t tick) {
  return static_cast<uint8_t>(((tick % kCounterModulo) + kCounterModulo) % kCounterModulo);
}

// The sender's side: the counter increments per frame and wraps at 16. The nodes tag tick k with k mod 16
// (set_counter) so that a receiver can match frames to ticks.
class Sender {
 public:
  bool protect_next(CanFrame& f) {
    const bool ok = protect(f, counter_);
    counter_ = static_cast<uint8_t>((counter_ + 1) % kCounterModulo);
    return ok;
  }
  void set_counter(uint8_t c) { counter_ = c % kCounterModulo; }
  uint8_t counter() const { return counter_; }

 private:
  uint8_t counter_ = 0;
};

// Result of one check, in profile 2's terms. Only kInitial, kOk and kOkSomeLost deliver the frame's data.
enum class Status : uint8_t {
  kInitial,        // the first frame since construction / reset(): accepted, its counter is the reference
  kOk,             // delta 1
  kOkSomeLost,     // delta 2: accepted, one frame counted lost
  kRepeated,       // delta 0: rejected
  kWrongSequence,  // delta > 2: rejected; the receiver follows the new counter and resynchronises
  kResync,         // in sequence but within the kResyncFrames after a wrong sequence: rejected
  kBadCrc,         // rejected
  kWrongDlc,       // right identifier, DLC not 8 or a remote frame: rejected
  kWrongId,        // not the identifier this receiver checks (or a 29-bit one): rejected
};
inline bool accepted(Status s) { return s == Status::kInitial || s == Status::kOk || s == Status::kOkSomeLost; }
const char* status_name(Status s);
Reject reject_of(Status s);  // kNone for accepted statuses

// Every frame a receiver checked lands in exactly one of accepted, repeated, wrong_sequence, resync, bad_crc,
// wrong_dlc, wrong_id; `lost` counts frames inferred missing from the counter (one per delta of 2).
struct Counters {
  uint64_t accepted = 0;
  uint64_t lost = 0;
  uint64_t repeated = 0;
  uint64_t wrong_sequence = 0;
  uint64_t resync = 0;
  uint64_t bad_crc = 0;
  uint64_t wrong_dlc = 0;
  uint64_t wrong_id = 0;
  uint64_t rejected() const { return repeated + wrong_sequence + resync + bad_crc + wrong_dlc + wrong_id; }
  uint64_t checked() const { return accepted + rejected(); }
  Counters& operator+=(const Counters& o);
};

// The receive state machine of one (receiver, protected frame ID).
class Receiver {
 public:
  explicit Receiver(uint32_t frame_id);
  Status check(const CanFrame& f);
  void reset();  // forget the reference counter (after an NMT reset of the sender): the next good frame is kInitial

  uint32_t frame_id() const { return frame_id_; }
  const Counters& counters() const { return counters_; }
  // rejections in a row of frames carrying this receiver's identifier (wrong-ID frames do not count); 0 after an
  // accepted frame. The bus-fault detection uses it (N rejections in a row = a fault).
  uint32_t consecutive_rejections() const { return consecutive_rejections_; }
  Status last_status() const { return last_; }

 private:
  Status reject(Status s);
  uint32_t frame_id_;
  bool have_reference_ = false;
  uint8_t reference_ = 0;  // the counter of the last frame with a good CRC that was not a repeat
  int resync_left_ = 0;
  uint32_t consecutive_rejections_ = 0;
  Status last_ = Status::kInitial;
  Counters counters_;
};

}  // namespace asv::legbus::e2e
