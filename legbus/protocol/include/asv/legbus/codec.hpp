// The leg bus's PDO frames <-> physical values (docs/legbus.md, "Frames" and "Codec"). The packing is generated at
// build time from legbus/asv_legbus.dbc by cantools; these wrappers compute each raw value exactly as cantools'
// encoder does: clamp the value to the signal's range first, then raw = nearbyint((value - offset) / scale) (round
// half to even). A value beyond its field is clamped and counted per signal (never undefined behaviour, not an
// error); NaN is clamped to the field's minimum and counted. Decoding returns physical values (raw * scale + offset,
// the generated decoder). SI units: m, rad, N, N m.
#pragma once

#include <cstdint>

#include "asv/legbus/can_frame.hpp"
#include "asv/legbus/canopen.hpp"

namespace asv::legbus {

struct Setpoint {
  double d1 = 0, d2 = 0, theta = 0;  // m, m, rad
  bool hold = false;                 // the leg controller holds (containment): keep the joints where they are
  bool support = false;              // the foot is in its support phase
  bool clamped = false;              // encode: set when any value was clamped here (or given true); decode: the bit
};

struct Feedback {
  double d1 = 0, d2 = 0, theta = 0;  // measured, m, m, rad
  bool holding = false;              // hydraulic lock engaged (ordered hold or watchdog)
  bool watchdog = false;             // no valid setpoint for the watchdog's number of SYNCs
  bool fault = false;                // actuator fault (an EMCY was sent)
  bool clamped = false;              // as Setpoint::clamped
};

struct Load {
  double f_d1 = 0, f_d2 = 0;  // actuator forces, N
  double torque_theta = 0;    // hip torque, N m
  uint8_t counter = 0;        // tick tag k mod 16 (not protected)
};

// Values clamped by the encoders, per signal.
struct ClampCounts {
  uint64_t d1 = 0, d2 = 0, theta = 0, f_d1 = 0, f_d2 = 0, torque_theta = 0;
  uint64_t total() const { return d1 + d2 + theta + f_d1 + f_d2 + torque_theta; }
  ClampCounts& operator+=(const ClampCounts& o);
};

// Encoders: the frame of `leg` (1..6) with its E2E counter (0..15; setpoint and feedback carry the CRC of
// e2e::protect). Return the number of values clamped in this frame (0..3), or -1 for a leg outside 1..6 (the frame
// is then left unchanged).
int encode_setpoint(int leg, const Setpoint& sp, uint8_t counter, CanFrame& out, ClampCounts& clamps);
int encode_feedback(int leg, const Feedback& fb, uint8_t counter, CanFrame& out, ClampCounts& clamps);
int encode_load(int leg, const Load& load, CanFrame& out, ClampCounts& clamps);

// Decoders: the leg from the identifier; wrong identifier / format / DLC rejected with a reason. They do not check
// the CRC or the counter (e2e::Receiver does). `in_range` is false when a raw value lies beyond its signal's
// range in the DBC (the field can hold more than the range; our encoders never send that): such a frame decodes to
// the values it carries, and the receiver should treat it as invalid.
struct DecodedSetpoint {
  int leg = 0;
  bool in_range = true;
  uint8_t counter = 0;
  uint8_t crc = 0;
  Setpoint value;
};
struct DecodedFeedback {
  int leg = 0;
  bool in_range = true;
  uint8_t counter = 0;
  uint8_t crc = 0;
  Feedback value;
};
struct DecodedLoad {
  int leg = 0;
  bool in_range = true;
  Load value;
};
Parsed<DecodedSetpoint> decode_setpoint(const CanFrame& f);
Parsed<DecodedFeedback> decode_feedback(const CanFrame& f);
Parsed<DecodedLoad> decode_load(const CanFrame& f);

// A field of the DBC as the codec uses it (from the generated signal table).
struct FieldRange {
  double scale, offset, minimum, maximum;
};
enum class Field : uint8_t { kD1, kD2, kTheta, kForceD1, kForceD2, kTorqueTheta };
// kD1, kD2, kTheta of a setpoint or feedback frame; kForceD1, kForceD2, kTorqueTheta of a load frame. `kind` is
// FrameKind::kSetpoint, kFeedback or kLoad, `leg` 1..6; an impossible combination gives all zeros.
FieldRange field_range(FrameKind kind, int leg, Field field);

}  // namespace asv::legbus
