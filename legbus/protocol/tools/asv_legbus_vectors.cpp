// asv_legbus_vectors: the C++ codec and E2E CRC as a filter, for the byte-for-byte comparison with cantools
// (tests/e2e/test_legbus_codec.py; docs/legbus.md, "Codec"). One request per line on stdin, one answer per line on
// stdout; numbers in shortest round-trip form (%.17g), frames as hex of their data bytes.
//   setpoint LEG COUNTER D1 D2 THETA HOLD SUPPORT CLAMPED            -> HEX CLAMPS
//   feedback LEG COUNTER D1 D2 THETA HOLDING WATCHDOG FAULT CLAMPED  -> HEX CLAMPS
//   load LEG COUNTER F_D1 F_D2 TORQUE_THETA                          -> HEX CLAMPS
//   decode ID HEX        -> setpoint/feedback: LEG COUNTER CRC D1 D2 THETA BITS... IN_RANGE;
//                           load: LEG COUNTER F_D1 F_D2 TORQUE IN_RANGE
//   crc DATA_ID HEX      -> the profile 2 CRC of the payload HEX (bytes 1.. then the data ID), 2 hex digits
//   dataid ID COUNTER    -> the data ID of a protected frame
//   nmt CMD NODE | sync [COUNTER] | emcy NODE CODE REGISTER HEX5 | heartbeat NODE STATE   -> ID DLC HEX
//   parse ID HEX         -> nmt CMD NODE | sync COUNTER | emcy NODE CODE REGISTER HEX5 | heartbeat NODE STATE
//                           | reject KIND: WHY      (HEX "-" = no data bytes; numbers in decimal or 0x hex)
//   nmtnext STATE CMD    -> the NMT state after the command
// A malformed request answers "error: ..." and the tool goes on.
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>

#include "asv/legbus/codec.hpp"
#include "asv/legbus/e2e.hpp"

using namespace asv::legbus;

namespace {

std::string hex(const CanFrame& f) {
  static const char* d = "0123456789ABCDEF";
  std::string s;
  for (int i = 0; i < f.dlc; ++i) {
    s += d[f.data[i] >> 4];
    s += d[f.data[i] & 15];
  }
  return s;
}

std::string frame_line(const CanFrame& f) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "0x%03X %u ", static_cast<unsigned>(f.id), static_cast<unsigned>(f.dlc));
  return buf + (f.dlc ? hex(f) : std::string("-"));
}

long number(const std::string& s) { return std::strtol(s.c_str(), nullptr, 0); }

bool unhex(const std::string& h0, CanFrame& f) {
  const std::string h = h0 == "-" ? std::string() : h0;
  if (h.size() % 2 || h.size() > 16) return false;
  f.dlc = static_cast<uint8_t>(h.size() / 2);
  for (size_t i = 0; i < h.size(); i += 2) {
    char* end = nullptr;
    const std::string b = h.substr(i, 2);
    const long v = std::strtol(b.c_str(), &end, 16);
    if (*end) return false;
    f.data[i / 2] = static_cast<uint8_t>(v);
  }
  return true;
}

std::string g(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string answer(const std::string& line) {
  std::istringstream in(line);
  std::string op;
  in >> op;
  ClampCounts clamps;
  CanFrame f;
  if (op == "setpoint" || op == "feedback") {
    int leg, counter, b1, b2, b3;
    double d1, d2, theta;
    if (!(in >> leg >> counter >> d1 >> d2 >> theta >> b1 >> b2 >> b3)) return "error: bad " + op + " request";
    int n;
    if (op == "setpoint") {
      n = encode_setpoint(leg, Setpoint{d1, d2, theta, b1 != 0, b2 != 0, b3 != 0}, static_cast<uint8_t>(counter), f,
                          clamps);
    } else {
      int b4;
      if (!(in >> b4)) return "error: bad feedback request";
      n = encode_feedback(leg, Feedback{d1, d2, theta, b1 != 0, b2 != 0, b3 != 0, b4 != 0},
                          static_cast<uint8_t>(counter), f, clamps);
    }
    if (n < 0) return "error: leg " + std::to_string(leg) + " outside 1..6";
    return hex(f) + " " + std::to_string(n);
  }
  if (op == "load") {
    int leg, counter;
    double a, b, c;
    if (!(in >> leg >> counter >> a >> b >> c)) return "error: bad load request";
    const int n = encode_load(leg, Load{a, b, c, static_cast<uint8_t>(counter)}, f, clamps);
    if (n < 0) return "error: leg " + std::to_string(leg) + " outside 1..6";
    return hex(f) + " " + std::to_string(n);
  }
  if (op == "decode") {
    std::string id, h;
    if (!(in >> id >> h) || !unhex(h, f)) return "error: bad decode request";
    f.id = static_cast<uint32_t>(std::strtoul(id.c_str(), nullptr, 0));
    switch (classify(f).kind) {
      case FrameKind::kSetpoint: {
        auto p = decode_setpoint(f);
        if (!p.ok()) return "reject " + std::string(reject_name(p.reject)) + ": " + p.why;
        const auto& v = p.value.value;
        return std::to_string(p.value.leg) + " " + std::to_string(p.value.counter) + " " + std::to_string(p.value.crc) +
               " " + g(v.d1) + " " + g(v.d2) + " " + g(v.theta) + " " + std::to_string(v.hold) + " " +
               std::to_string(v.support) + " " + std::to_string(v.clamped) + " " + std::to_string(p.value.in_range);
      }
      case FrameKind::kFeedback: {
        auto p = decode_feedback(f);
        if (!p.ok()) return "reject " + std::string(reject_name(p.reject)) + ": " + p.why;
        const auto& v = p.value.value;
        return std::to_string(p.value.leg) + " " + std::to_string(p.value.counter) + " " + std::to_string(p.value.crc) +
               " " + g(v.d1) + " " + g(v.d2) + " " + g(v.theta) + " " + std::to_string(v.holding) + " " +
               std::to_string(v.watchdog) + " " + std::to_string(v.fault) + " " + std::to_string(v.clamped) + " " +
               std::to_string(p.value.in_range);
      }
      case FrameKind::kLoad: {
        auto p = decode_load(f);
        if (!p.ok()) return "reject " + std::string(reject_name(p.reject)) + ": " + p.why;
        const auto& v = p.value.value;
        return std::to_string(p.value.leg) + " " + std::to_string(v.counter) + " " + g(v.f_d1) + " " + g(v.f_d2) + " " +
               g(v.torque_theta) + " " + std::to_string(p.value.in_range);
      }
      default:
        return "reject wrong_id: " + describe(f) + ": not a setpoint, feedback or load frame";
    }
  }
  if (op == "crc") {
    int id;
    std::string h;
    if (!(in >> id >> h) || !unhex(h, f) || id < 0 || id > 255) return "error: bad crc request";
    char buf[8];
    std::snprintf(buf, sizeof buf, "%02X", e2e::profile2_crc(f, static_cast<uint8_t>(id)));
    return buf;
  }
  if (op == "dataid") {
    std::string id;
    int counter;
    if (!(in >> id >> counter)) return "error: bad dataid request";
    const uint32_t fid = static_cast<uint32_t>(std::strtoul(id.c_str(), nullptr, 0));
    if (!e2e::is_protected(fid)) return "error: not a protected frame";
    return std::to_string(e2e::data_id(fid, static_cast<uint8_t>(counter)));
  }
  if (op == "nmt") {
    std::string c, n;
    if (!(in >> c >> n)) return "error: bad nmt request";
    return frame_line(make_nmt(static_cast<NmtCommand>(number(c)), static_cast<uint8_t>(number(n))));
  }
  if (op == "sync") {
    std::string c;
    return frame_line(make_sync(in >> c ? static_cast<uint8_t>(number(c)) : 0));
  }
  if (op == "emcy") {
    std::string n, code, reg, h;
    CanFrame m;
    if (!(in >> n >> code >> reg >> h) || !unhex(h, m) || m.dlc != 5) return "error: bad emcy request";
    Emcy e;
    e.node = static_cast<uint8_t>(number(n));
    e.error_code = static_cast<uint16_t>(number(code));
    e.error_register = static_cast<uint8_t>(number(reg));
    for (int i = 0; i < 5; ++i) e.manufacturer[i] = m.data[i];
    return frame_line(make_emcy(e));
  }
  if (op == "heartbeat") {
    std::string n, st;
    if (!(in >> n >> st)) return "error: bad heartbeat request";
    return frame_line(make_heartbeat(static_cast<uint8_t>(number(n)), static_cast<NmtState>(number(st))));
  }
  if (op == "parse") {
    std::string id, h;
    if (!(in >> id >> h) || !unhex(h, f)) return "error: bad parse request";
    f.id = static_cast<uint32_t>(number(id));
    auto rej = [](Reject r, const std::string& why) { return "reject " + std::string(reject_name(r)) + ": " + why; };
    switch (classify(f).kind) {
      case FrameKind::kNmt: {
        const auto p = parse_nmt(f);
        if (!p.ok()) return rej(p.reject, p.why);
        return "nmt " + std::to_string(static_cast<int>(p.value.command)) + " " + std::to_string(p.value.node);
      }
      case FrameKind::kSync: {
        const auto p = parse_sync(f);
        if (!p.ok()) return rej(p.reject, p.why);
        return "sync " + std::to_string(p.value.counter);
      }
      case FrameKind::kEmcy: {
        const auto p = parse_emcy(f);
        if (!p.ok()) return rej(p.reject, p.why);
        CanFrame m;
        m.dlc = 5;
        for (int i = 0; i < 5; ++i) m.data[i] = p.value.manufacturer[i];
        return "emcy " + std::to_string(p.value.node) + " " + std::to_string(p.value.error_code) + " " +
               std::to_string(p.value.error_register) + " " + hex(m);
      }
      case FrameKind::kHeartbeat: {
        const auto p = parse_heartbeat(f);
        if (!p.ok()) return rej(p.reject, p.why);
        return "heartbeat " + std::to_string(p.value.node) + " " + std::to_string(static_cast<int>(p.value.state));
      }
      default:
        return rej(Reject::kWrongId, describe(f) + ": not an NMT, SYNC, EMCY or heartbeat frame of the leg bus");
    }
  }
  if (op == "nmtnext") {
    std::string st, c;
    if (!(in >> st >> c)) return "error: bad nmtnext request";
    return std::to_string(
        static_cast<int>(nmt_next_state(static_cast<NmtState>(number(st)), static_cast<NmtCommand>(number(c)))));
  }
  return "error: unknown request '" + op +
         "' (setpoint, feedback, load, decode, crc, dataid, nmt, sync, emcy, heartbeat, parse, nmtnext)";
}

}  // namespace

int main() {
  std::ios::sync_with_stdio(false);
  std::string line;
  std::string out;
  while (std::getline(std::cin, line)) {
    out += answer(line);
    out += '\n';
    if (out.size() > (1 << 16)) {
      std::fwrite(out.data(), 1, out.size(), stdout);
      out.clear();
    }
  }
  std::fwrite(out.data(), 1, out.size(), stdout);
  return 0;
}
