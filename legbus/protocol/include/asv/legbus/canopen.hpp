// CiA 301 identifiers and the CANopen frames of the leg bus: NMT, SYNC, EMCY, heartbeat (docs/legbus.md,
// "Identifiers" and "CANopen frames"). Pure builders and strict parsers: a parser rejects, with a reason, any frame
// that is not exactly what CiA 301 allows (wrong identifier, DLC, command, node or state). No sockets, no clocks.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "asv/legbus/can_frame.hpp"

namespace asv::legbus {

inline constexpr int kLegs = 6;

// Node IDs (CiA 301: 1..127): actuator board of leg n = n (1..6); leg controller n = 0x10 + n (0x11..0x16).
inline constexpr uint8_t kLegControllerNodeBase = 0x10;
constexpr uint8_t actuator_node(int leg) { return static_cast<uint8_t>(leg); }
constexpr uint8_t leg_controller_node(int leg) { return static_cast<uint8_t>(kLegControllerNodeBase + leg); }
constexpr bool valid_leg(int leg) { return leg >= 1 && leg <= kLegs; }

// COB-IDs (CiA 301 predefined connection set). Lower ID = higher priority on the bus.
inline constexpr uint32_t kNmtId = 0x000;
inline constexpr uint32_t kSyncId = 0x080;
inline constexpr uint32_t kEmcyBase = 0x080;       // + node (1..127)
inline constexpr uint32_t kTpdo1Base = 0x180;      // + actuator node: feedback
inline constexpr uint32_t kRpdo1Base = 0x200;      // + actuator node: setpoint
inline constexpr uint32_t kTpdo2Base = 0x280;      // + actuator node: load
inline constexpr uint32_t kHeartbeatBase = 0x700;  // + node (1..127)

constexpr uint32_t feedback_id(int leg) { return kTpdo1Base + actuator_node(leg); }
constexpr uint32_t setpoint_id(int leg) { return kRpdo1Base + actuator_node(leg); }
constexpr uint32_t load_id(int leg) { return kTpdo2Base + actuator_node(leg); }
constexpr uint32_t emcy_id(uint8_t node) { return kEmcyBase + node; }
constexpr uint32_t heartbeat_id(uint8_t node) { return kHeartbeatBase + node; }

// Why a frame was rejected. One enum for every parser and the E2E receiver, so every rejection has one counter.
enum class Reject : uint8_t {
  kNone = 0,
  kWrongId,         // identifier not the expected one (also: a 29-bit identifier)
  kWrongDlc,        // data length not the frame's (also: a remote frame)
  kUnknownCommand,  // NMT command not in CiA 301
  kBadNode,         // node ID outside 0..127 (NMT) or not a leg bus node
  kBadState,        // heartbeat state not one of CiA 301's
  kBadValue,        // SYNC counter outside 1..240
  kBadCrc,          // E2E: CRC mismatch
  kRepeated,        // E2E: counter delta 0
  kWrongSequence,   // E2E: counter delta > 2
  kResync,          // E2E: in sequence, but still resynchronising after a wrong sequence
};
const char* reject_name(Reject r);

template <class T>
struct Parsed {
  T value{};
  Reject reject = Reject::kNone;
  std::string why;  // filled only when rejected: the frame, the field, its value and what is accepted
  bool ok() const { return reject == Reject::kNone; }
};

// ---- NMT (COB-ID 0x000, DLC 2: command, node; node 0 = every node) ----
enum class NmtCommand : uint8_t {
  kStart = 0x01,
  kStop = 0x02,  // "stop all nodes" to node 0 is the leg bus's ESTOP
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};
struct Nmt {
  NmtCommand command = NmtCommand::kStop;
  uint8_t node = 0;  // 0 = all nodes
  bool addresses(uint8_t own_node) const { return node == 0 || node == own_node; }
};
CanFrame make_nmt(NmtCommand command, uint8_t node);
inline CanFrame make_estop() { return make_nmt(NmtCommand::kStop, 0); }
Parsed<Nmt> parse_nmt(const CanFrame& f);
const char* nmt_command_name(NmtCommand c);

// NMT states as the heartbeat reports them, and the state a node enters on a command (CiA 301 NMT slave state
// machine; a reset ends in boot-up, after which the node sends its boot-up heartbeat and enters pre-operational).
enum class NmtState : uint8_t { kBootUp = 0x00, kStopped = 0x04, kOperational = 0x05, kPreOperational = 0x7F };
NmtState nmt_next_state(NmtState current, NmtCommand command);
const char* nmt_state_name(NmtState s);

// ---- SYNC (COB-ID 0x080, DLC 0; or DLC 1 with a counter 1..240, CiA 301) ----
struct Sync {
  uint8_t counter = 0;  // 0 = no counter (DLC 0)
};
CanFrame make_sync(uint8_t counter = 0);  // counter 0 gives DLC 0
Parsed<Sync> parse_sync(const CanFrame& f);

// ---- EMCY (COB-ID 0x080 + node, DLC 8: error code u16 LE, error register u8, 5 manufacturer bytes) ----
namespace emcy {
inline constexpr uint16_t kNoError = 0x0000;  // error reset: the node's errors cleared
inline constexpr uint16_t kGeneric = 0x1000;
inline constexpr uint16_t kDeviceHardware = 0x5000;
inline constexpr uint16_t kCanOverrun = 0x8110;
inline constexpr uint16_t kErrorPassive = 0x8120;
inline constexpr uint16_t kHeartbeatError = 0x8130;
inline constexpr uint16_t kRecoveredFromBusOff = 0x8140;
inline constexpr uint16_t kProtocolError = 0x8200;
inline constexpr uint16_t kPdoLengthError = 0x8210;
inline constexpr uint16_t kRpdoTimeout = 0x8250;     // the actuator's watchdog: no valid setpoint for N SYNCs
inline constexpr uint16_t kFollowingError = 0x8611;  // CiA 402: the joint does not follow its setpoint
// error register (object 0x1001) bits
inline constexpr uint8_t kRegGeneric = 0x01;
inline constexpr uint8_t kRegCommunication = 0x10;
inline constexpr uint8_t kRegManufacturer = 0x80;
}  // namespace emcy
struct Emcy {
  uint8_t node = 0;  // from the COB-ID
  uint16_t error_code = 0;
  uint8_t error_register = 0;
  std::array<uint8_t, 5> manufacturer{};
};
CanFrame make_emcy(const Emcy& e);  // node 1..127
Parsed<Emcy> parse_emcy(const CanFrame& f);

// ---- heartbeat (COB-ID 0x700 + node, DLC 1: the NMT state) ----
struct Heartbeat {
  uint8_t node = 0;
  NmtState state = NmtState::kBootUp;
};
CanFrame make_heartbeat(uint8_t node, NmtState state);
Parsed<Heartbeat> parse_heartbeat(const CanFrame& f);

// ---- which frame of the leg bus an identifier is ----
enum class FrameKind : uint8_t { kUnknown, kNmt, kSync, kEmcy, kFeedback, kSetpoint, kLoad, kHeartbeat };
struct FrameInfo {
  FrameKind kind = FrameKind::kUnknown;
  uint8_t node = 0;  // EMCY and heartbeat: the sending node; PDOs: the actuator node
  int leg = 0;       // 1..6 for the PDOs and for the nodes of a leg; 0 otherwise
};
// Only 11-bit data frames of the leg bus's nodes (actuators 1..6, leg controllers 0x11..0x16) are known.
FrameInfo classify(const CanFrame& f);
const char* frame_kind_name(FrameKind k);
// the leg a node belongs to (1..6), or 0
constexpr int leg_of_node(uint8_t node) {
  return valid_leg(node) ? node : (valid_leg(node - kLegControllerNodeBase) ? node - kLegControllerNodeBase : 0);
}

// "0x123 [3] 01 02 03" (for messages)
std::string describe(const CanFrame& f);

}  // namespace asv::legbus
