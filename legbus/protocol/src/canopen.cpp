// CiA 301 frames of the leg bus (docs/legbus.md, "CANopen frames").
#include "asv/legbus/canopen.hpp"

#include <cstdio>

namespace asv::legbus {

const char* reject_name(Reject r) {
  switch (r) {
    case Reject::kNone:
      return "none";
    case Reject::kWrongId:
      return "wrong_id";
    case Reject::kWrongDlc:
      return "wrong_dlc";
    case Reject::kUnknownCommand:
      return "unknown_command";
    case Reject::kBadNode:
      return "bad_node";
    case Reject::kBadState:
      return "bad_state";
    case Reject::kBadValue:
      return "bad_value";
    case Reject::kBadCrc:
      return "bad_crc";
    case Reject::kRepeated:
      return "repeated";
    case Reject::kWrongSequence:
      return "wrong_sequence";
    case Reject::kResync:
      return "resync";
  }
  return "?";
}

std::string describe(const CanFrame& f) {
  char buf[64];
  int n = std::snprintf(buf, sizeof buf, f.extended ? "0x%08X%s [%u]" : "0x%03X%s [%u]", static_cast<unsigned>(f.id),
                        f.remote ? " RTR" : "", static_cast<unsigned>(f.dlc));
  std::string s(buf, n > 0 ? static_cast<size_t>(n) : 0);
  for (int i = 0; i < f.dlc && i < kMaxDataBytes && !f.remote; ++i) {
    std::snprintf(buf, sizeof buf, " %02X", f.data[i]);
    s += buf;
  }
  return s;
}

namespace {

template <class T>
Parsed<T> rejected(Reject r, const CanFrame& f, const std::string& what) {
  Parsed<T> p;
  p.reject = r;
  p.why = describe(f) + ": " + what;
  return p;
}

// the identifier and format a parser expects; empty when they match
template <class T>
bool check_frame(const CanFrame& f, uint32_t id, int dlc_lo, int dlc_hi, const char* name, Parsed<T>& out) {
  char buf[160];
  if (f.extended || f.id != id) {
    std::snprintf(buf, sizeof buf, "not a %s frame (expected the 11-bit identifier 0x%03X)", name,
                  static_cast<unsigned>(id));
    out = rejected<T>(Reject::kWrongId, f, buf);
    return false;
  }
  if (f.remote || f.dlc < dlc_lo || f.dlc > dlc_hi) {
    if (dlc_lo == dlc_hi)
      std::snprintf(buf, sizeof buf, "%s: DLC %u%s, expected a data frame with DLC %d", name,
                    static_cast<unsigned>(f.dlc), f.remote ? " (remote frame)" : "", dlc_lo);
    else
      std::snprintf(buf, sizeof buf, "%s: DLC %u%s, expected a data frame with DLC %d..%d", name,
                    static_cast<unsigned>(f.dlc), f.remote ? " (remote frame)" : "", dlc_lo, dlc_hi);
    out = rejected<T>(Reject::kWrongDlc, f, buf);
    return false;
  }
  return true;
}

CanFrame frame(uint32_t id, uint8_t dlc) {
  CanFrame f;
  f.id = id;
  f.dlc = dlc;
  return f;
}

bool known_nmt_command(uint8_t c) { return c == 0x01 || c == 0x02 || c == 0x80 || c == 0x81 || c == 0x82; }

bool known_state(uint8_t s) { return s == 0x00 || s == 0x04 || s == 0x05 || s == 0x7F; }

bool leg_bus_node(uint8_t node) { return leg_of_node(node) != 0; }

}  // namespace

const char* nmt_command_name(NmtCommand c) {
  switch (c) {
    case NmtCommand::kStart:
      return "start";
    case NmtCommand::kStop:
      return "stop";
    case NmtCommand::kEnterPreOperational:
      return "enter pre-operational";
    case NmtCommand::kResetNode:
      return "reset node";
    case NmtCommand::kResetCommunication:
      return "reset communication";
  }
  return "?";
}

const char* nmt_state_name(NmtState s) {
  switch (s) {
    case NmtState::kBootUp:
      return "boot-up";
    case NmtState::kStopped:
      return "stopped";
    case NmtState::kOperational:
      return "operational";
    case NmtState::kPreOperational:
      return "pre-operational";
  }
  return "?";
}

CanFrame make_nmt(NmtCommand command, uint8_t node) {
  CanFrame f = frame(kNmtId, 2);
  f.data[0] = static_cast<uint8_t>(command);
  f.data[1] = node;
  return f;
}

Parsed<Nmt> parse_nmt(const CanFrame& f) {
  Parsed<Nmt> p;
  if (!check_frame(f, kNmtId, 2, 2, "NMT", p)) return p;
  char buf[160];
  if (!known_nmt_command(f.data[0])) {
    std::snprintf(buf, sizeof buf,
                  "NMT command 0x%02X unknown (CiA 301: 0x01 start, 0x02 stop, 0x80 pre-operational, 0x81 reset "
                  "node, 0x82 reset communication)",
                  f.data[0]);
    return rejected<Nmt>(Reject::kUnknownCommand, f, buf);
  }
  if (f.data[1] > 127) {
    std::snprintf(buf, sizeof buf, "NMT node %u outside 0..127 (0 = all nodes)", f.data[1]);
    return rejected<Nmt>(Reject::kBadNode, f, buf);
  }
  p.value.command = static_cast<NmtCommand>(f.data[0]);
  p.value.node = f.data[1];
  return p;
}

NmtState nmt_next_state(NmtState current, NmtCommand command) {
  switch (command) {
    case NmtCommand::kStart:
      return current == NmtState::kBootUp ? current : NmtState::kOperational;
    case NmtCommand::kStop:
      return current == NmtState::kBootUp ? current : NmtState::kStopped;
    case NmtCommand::kEnterPreOperational:
      return current == NmtState::kBootUp ? current : NmtState::kPreOperational;
    case NmtCommand::kResetNode:
    case NmtCommand::kResetCommunication:
      return NmtState::kBootUp;
  }
  return current;
}

CanFrame make_sync(uint8_t counter) {
  CanFrame f = frame(kSyncId, counter == 0 ? 0 : 1);
  if (counter != 0) f.data[0] = counter;
  return f;
}

Parsed<Sync> parse_sync(const CanFrame& f) {
  Parsed<Sync> p;
  if (!check_frame(f, kSyncId, 0, 1, "SYNC", p)) return p;
  if (f.dlc == 1) {
    if (f.data[0] < 1 || f.data[0] > 240) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "SYNC counter %u outside 1..240 (CiA 301)", f.data[0]);
      return rejected<Sync>(Reject::kBadValue, f, buf);
    }
    p.value.counter = f.data[0];
  }
  return p;
}

CanFrame make_emcy(const Emcy& e) {
  CanFrame f = frame(emcy_id(e.node), 8);
  f.data[0] = static_cast<uint8_t>(e.error_code & 0xFF);
  f.data[1] = static_cast<uint8_t>(e.error_code >> 8);
  f.data[2] = e.error_register;
  for (int i = 0; i < 5; ++i) f.data[3 + i] = e.manufacturer[i];
  return f;
}

Parsed<Emcy> parse_emcy(const CanFrame& f) {
  Parsed<Emcy> p;
  const uint8_t node = static_cast<uint8_t>(f.id - kEmcyBase);
  if (f.extended || f.id <= kEmcyBase || f.id > kEmcyBase + 127 || !leg_bus_node(node)) {
    return rejected<Emcy>(Reject::kWrongId, f,
                          "not an EMCY of a leg bus node (expected 0x080 + node, node 1..6 or 0x11..0x16)");
  }
  if (!check_frame(f, f.id, 8, 8, "EMCY", p)) return p;
  p.value.node = node;
  p.value.error_code = static_cast<uint16_t>(f.data[0] | (f.data[1] << 8));
  p.value.error_register = f.data[2];
  for (int i = 0; i < 5; ++i) p.value.manufacturer[i] = f.data[3 + i];
  return p;
}

CanFrame make_heartbeat(uint8_t node, NmtState state) {
  CanFrame f = frame(heartbeat_id(node), 1);
  f.data[0] = static_cast<uint8_t>(state);
  return f;
}

Parsed<Heartbeat> parse_heartbeat(const CanFrame& f) {
  Parsed<Heartbeat> p;
  const uint8_t node = static_cast<uint8_t>(f.id - kHeartbeatBase);
  if (f.extended || f.id <= kHeartbeatBase || f.id > kHeartbeatBase + 127 || !leg_bus_node(node)) {
    return rejected<Heartbeat>(Reject::kWrongId, f,
                               "not a heartbeat of a leg bus node (expected 0x700 + node, node 1..6 or 0x11..0x16)");
  }
  if (!check_frame(f, f.id, 1, 1, "heartbeat", p)) return p;
  if (!known_state(f.data[0])) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "heartbeat state 0x%02X unknown (CiA 301: 0x00 boot-up, 0x04 stopped, 0x05 operational, 0x7F "
                  "pre-operational)",
                  f.data[0]);
    return rejected<Heartbeat>(Reject::kBadState, f, buf);
  }
  p.value.node = node;
  p.value.state = static_cast<NmtState>(f.data[0]);
  return p;
}

FrameInfo classify(const CanFrame& f) {
  FrameInfo info;
  if (f.extended || f.id > kStandardIdMask) return info;
  const uint32_t id = f.id;
  if (id == kNmtId) {
    info.kind = FrameKind::kNmt;
    return info;
  }
  if (id == kSyncId) {
    info.kind = FrameKind::kSync;
    return info;
  }
  const uint32_t base = id & 0x780, low = id & 0x7F;
  const uint8_t node = static_cast<uint8_t>(low);
  const int leg = leg_of_node(node);
  if (leg == 0) return info;
  const bool actuator = valid_leg(node);
  switch (base) {
    case kEmcyBase:
      info.kind = FrameKind::kEmcy;
      break;
    case kHeartbeatBase:
      info.kind = FrameKind::kHeartbeat;
      break;
    case kTpdo1Base:
      info.kind = actuator ? FrameKind::kFeedback : FrameKind::kUnknown;
      break;
    case kRpdo1Base:
      info.kind = actuator ? FrameKind::kSetpoint : FrameKind::kUnknown;
      break;
    case kTpdo2Base:
      info.kind = actuator ? FrameKind::kLoad : FrameKind::kUnknown;
      break;
    default:
      break;
  }
  if (info.kind != FrameKind::kUnknown) {
    info.node = node;
    info.leg = leg;
  }
  return info;
}

const char* frame_kind_name(FrameKind k) {
  switch (k) {
    case FrameKind::kUnknown:
      return "unknown";
    case FrameKind::kNmt:
      return "NMT";
    case FrameKind::kSync:
      return "SYNC";
    case FrameKind::kEmcy:
      return "EMCY";
    case FrameKind::kFeedback:
      return "feedback";
    case FrameKind::kSetpoint:
      return "setpoint";
    case FrameKind::kLoad:
      return "load";
    case FrameKind::kHeartbeat:
      return "heartbeat";
  }
  return "?";
}

}  // namespace asv::legbus
