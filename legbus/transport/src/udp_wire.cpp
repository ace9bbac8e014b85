// The udp_multicast wire format (udp_wire.hpp): a small strict msgpack writer and reader for the
// one map python-can sends (the msgpack specification: github.com/msgpack/msgpack/blob/master/spec.md).
#include "asv/legbus/udp_wire.hpp"

#include <cmath>
#include <cstring>
#include <string_view>

namespace asv::legbus {
namespace {

// ------------------------------------------------------------------------------------ writer
void put_be(std::vector<uint8_t>& out, uint64_t v, int bytes) {
  for (int i = bytes - 1; i >= 0; --i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put_str(std::vector<uint8_t>& out, std::string_view s) {  // keys only: < 32 bytes, fixstr
  out.push_back(static_cast<uint8_t>(0xA0 | s.size()));
  out.insert(out.end(), s.begin(), s.end());
}
void put_bool(std::vector<uint8_t>& out, bool b) { out.push_back(b ? 0xC3 : 0xC2); }
void put_uint(std::vector<uint8_t>& out, uint64_t v) {  // the smallest encoding, as msgpack-python chooses
  if (v < 0x80) {
    out.push_back(static_cast<uint8_t>(v));
  } else if (v <= 0xFF) {
    out.push_back(0xCC), put_be(out, v, 1);
  } else if (v <= 0xFFFF) {
    out.push_back(0xCD), put_be(out, v, 2);
  } else if (v <= 0xFFFFFFFFull) {
    out.push_back(0xCE), put_be(out, v, 4);
  } else {
    out.push_back(0xCF), put_be(out, v, 8);
  }
}

// ------------------------------------------------------------------------------------ reader
struct Reader {
  const uint8_t* p;
  std::size_t n, pos = 0;
  bool have(std::size_t k) const { return n - pos >= k; }
  uint64_t be(int bytes) {
    uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v = (v << 8) | p[pos++];
    return v;
  }
};

// msgpack-python (raw=False) decodes every str as strict UTF-8: invalid text makes the datagram invalid.
bool valid_utf8(const uint8_t* s, std::size_t n) {
  std::size_t i = 0;
  while (i < n) {
    const uint8_t c = s[i];
    int len;
    uint32_t cp;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      len = 2, cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      len = 3, cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      len = 4, cp = c & 0x07;
    } else {
      return false;
    }
    if (n - i < static_cast<std::size_t>(len)) return false;
    for (int k = 1; k < len; ++k) {
      if ((s[i + k] & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (s[i + k] & 0x3F);
    }
    static constexpr uint32_t kMin[5] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < kMin[len] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
    i += len;
  }
  return true;
}

// The kinds of value the frame map cares about.
enum class Kind { Nil, Bool, UInt, NegInt, Float, Str, Bin, Other };

struct Value {
  Kind kind = Kind::Other;
  bool b = false;
  uint64_t u = 0;
  double f = 0;
  const uint8_t* bytes = nullptr;  // Str, Bin
  std::size_t len = 0;
  bool is_map = false;
  std::size_t map_size = 0;
};

// Reads one value at r.pos (containers: only their header when `header_only`), false when malformed.
bool read_value(Reader& r, Value& v, int depth, bool header_only);

bool skip_n(Reader& r, uint64_t count, int depth) {
  // every element is at least one byte: a count beyond the rest is malformed (and bounds the work)
  if (count > r.n - r.pos) return false;
  Value tmp;
  for (uint64_t i = 0; i < count; ++i)
    if (!read_value(r, tmp, depth + 1, false)) return false;
  return true;
}

bool read_bytes(Reader& r, Value& v, std::size_t len, Kind kind) {
  if (!r.have(len)) return false;
  v.kind = kind, v.bytes = r.p + r.pos, v.len = len;
  r.pos += len;
  return kind != Kind::Str || valid_utf8(v.bytes, v.len);
}

bool read_value(Reader& r, Value& v, int depth, bool header_only) {
  if (depth > kMaxMsgpackDepth || !r.have(1)) return false;
  v = Value{};
  const uint8_t t = r.p[r.pos++];
  auto container = [&](uint64_t count, bool map) {
    if (map) {
      v.is_map = true, v.map_size = count;
      if (count > (r.n - r.pos) / 2) return false;
    }
    return header_only || skip_n(r, map ? 2 * count : count, depth);
  };
  if (t <= 0x7F) return v.kind = Kind::UInt, v.u = t, true;
  if (t >= 0xE0) return v.kind = Kind::NegInt, true;
  if (t >= 0xA0 && t <= 0xBF) return read_bytes(r, v, t & 0x1F, Kind::Str);
  if (t >= 0x80 && t <= 0x8F) return container(t & 0x0F, true);
  if (t >= 0x90 && t <= 0x9F) return container(t & 0x0F, false);
  switch (t) {
    case 0xC0:
      return v.kind = Kind::Nil, true;
    case 0xC2:
    case 0xC3:
      return v.kind = Kind::Bool, v.b = t == 0xC3, true;
    case 0xC4:
    case 0xC5:
    case 0xC6: {
      const int w = 1 << (t - 0xC4);
      if (!r.have(w)) return false;
      return read_bytes(r, v, r.be(w), Kind::Bin);
    }
    case 0xC7:
    case 0xC8:
    case 0xC9: {  // ext 8/16/32: a length, a type byte, the data
      const int w = 1 << (t - 0xC7);
      if (!r.have(w)) return false;
      const uint64_t len = r.be(w);
      if (!r.have(1 + len)) return false;
      r.pos += 1 + len;
      return true;
    }
    case 0xCA: {
      if (!r.have(4)) return false;
      const uint32_t bits = static_cast<uint32_t>(r.be(4));
      float f;
      std::memcpy(&f, &bits, 4);
      return v.kind = Kind::Float, v.f = f, true;
    }
    case 0xCB: {
      if (!r.have(8)) return false;
      const uint64_t bits = r.be(8);
      double d;
      std::memcpy(&d, &bits, 8);
      return v.kind = Kind::Float, v.f = d, true;
    }
    case 0xCC:
    case 0xCD:
    case 0xCE:
    case 0xCF: {
      const int w = 1 << (t - 0xCC);
      if (!r.have(w)) return false;
      return v.kind = Kind::UInt, v.u = r.be(w), true;
    }
    case 0xD0:
    case 0xD1:
    case 0xD2:
    case 0xD3: {
      const int w = 1 << (t - 0xD0);
      if (!r.have(w)) return false;
      const uint64_t raw = r.be(w);
      const bool negative = (raw >> (8 * w - 1)) & 1;
      if (negative) return v.kind = Kind::NegInt, true;
      return v.kind = Kind::UInt, v.u = raw, true;  // a signed encoding of a non-negative value
    }
    case 0xD4:
    case 0xD5:
    case 0xD6:
    case 0xD7:
    case 0xD8: {  // fixext 1/2/4/8/16
      const std::size_t len = std::size_t{1} << (t - 0xD4);
      if (!r.have(1 + len)) return false;
      r.pos += 1 + len;
      return true;
    }
    case 0xD9:
    case 0xDA:
    case 0xDB: {
      const int w = 1 << (t - 0xD9);
      if (!r.have(w)) return false;
      return read_bytes(r, v, r.be(w), Kind::Str);
    }
    case 0xDC:
    case 0xDD:
    case 0xDE:
    case 0xDF: {
      const int w = (t == 0xDC || t == 0xDE) ? 2 : 4;
      if (!r.have(w)) return false;
      return container(r.be(w), t >= 0xDE);
    }
    default:  // 0xC1: never used
      return false;
  }
}

constexpr std::string_view kKeys[] = {
    "timestamp", "arbitration_id", "is_extended_id", "is_remote_frame", "is_error_frame",       "channel",
    "dlc",       "data",           "is_fd",          "bitrate_switch",  "error_state_indicator"};
enum Key { kTimestamp, kId, kExtended, kRemote, kError, kChannel, kDlc, kData, kFd, kBrs, kEsi, kKeyCount };

}  // namespace

void pack_datagram(const CanFrame& f, double timestamp, std::vector<uint8_t>& out) {
  out.push_back(0x80 | kKeyCount);
  put_str(out, kKeys[kTimestamp]);
  uint64_t bits;
  std::memcpy(&bits, &timestamp, 8);
  out.push_back(0xCB), put_be(out, bits, 8);
  put_str(out, kKeys[kId]), put_uint(out, f.id);
  put_str(out, kKeys[kExtended]), put_bool(out, f.extended);
  put_str(out, kKeys[kRemote]), put_bool(out, f.remote);
  put_str(out, kKeys[kError]), put_bool(out, false);
  put_str(out, kKeys[kChannel]), out.push_back(0xC0);
  put_str(out, kKeys[kDlc]), put_uint(out, f.dlc);
  // python-can: a remote frame's data is empty, its dlc the requested length
  const std::size_t n = f.remote ? 0 : f.dlc;
  put_str(out, kKeys[kData]), out.push_back(0xC4), out.push_back(static_cast<uint8_t>(n));
  out.insert(out.end(), f.data.begin(), f.data.begin() + n);
  put_str(out, kKeys[kFd]), put_bool(out, false);
  put_str(out, kKeys[kBrs]), put_bool(out, false);
  put_str(out, kKeys[kEsi]), put_bool(out, false);
}

ParseResult parse_datagram(const uint8_t* data, std::size_t size) {
  ParseResult res;
  if (size > kMaxDatagram) return res.reject = WireReject::Oversize, res;
  // 1. exactly one well-formed msgpack object
  {
    Reader whole{data, size};
    Value v;
    if (!read_value(whole, v, 0, false) || whole.pos != size) return res.reject = WireReject::Malformed, res;
    if (!v.is_map) return res.reject = WireReject::NotAMap, res;
  }
  // 2. the map's entries (well-formed by now)
  Reader r{data, size};
  Value head;
  read_value(r, head, 0, true);
  Value vals[kKeyCount];
  bool seen[kKeyCount] = {};
  std::optional<WireReject> type_error;
  for (std::size_t i = 0; i < head.map_size; ++i) {
    Value key;
    read_value(r, key, 1, false);
    int k = -1;
    if (key.kind == Kind::Str) {
      const std::string_view name(reinterpret_cast<const char*>(key.bytes), key.len);
      for (int j = 0; j < kKeyCount; ++j)
        if (kKeys[j] == name) k = j;
    }
    if (k < 0 || seen[k]) return res.reject = WireReject::BadKey, res;
    seen[k] = true;
    read_value(r, vals[k], 1, false);
  }
  for (bool s : seen)
    if (!s) return res.reject = WireReject::MissingKey, res;
  // 3. types
  auto is = [&](int k, Kind kind) { return vals[k].kind == kind; };
  for (int k : {kExtended, kRemote, kError, kFd, kBrs, kEsi})
    if (!is(k, Kind::Bool)) type_error = WireReject::BadType;
  if (!is(kTimestamp, Kind::Float) && !is(kTimestamp, Kind::UInt) && !is(kTimestamp, Kind::NegInt))
    type_error = WireReject::BadType;
  if (!is(kId, Kind::UInt) && !is(kId, Kind::NegInt)) type_error = WireReject::BadType;
  if (!is(kDlc, Kind::UInt) && !is(kDlc, Kind::NegInt)) type_error = WireReject::BadType;
  if (!is(kData, Kind::Bin)) type_error = WireReject::BadType;
  if (!is(kChannel, Kind::Nil) && !is(kChannel, Kind::Str) && !is(kChannel, Kind::UInt) && !is(kChannel, Kind::NegInt))
    type_error = WireReject::BadType;
  if (type_error) return res.reject = type_error, res;
  // 4. values, as python-can's Message(check=True) checks them (classic CAN)
  const Value& ts = vals[kTimestamp];
  const double t = ts.kind == Kind::Float ? ts.f : ts.kind == Kind::UInt ? static_cast<double>(ts.u) : -1.0;
  const bool ext = vals[kExtended].b, remote = vals[kRemote].b;
  if (!std::isfinite(t) || t < 0) return res.reject = WireReject::BadValue, res;
  if (is(kId, Kind::NegInt) || vals[kId].u > (ext ? kExtendedIdMask : kStandardIdMask))
    return res.reject = WireReject::BadValue, res;
  if (remote && vals[kError].b) return res.reject = WireReject::BadValue, res;
  if (vals[kFd].b || vals[kError].b) return res.reject = WireReject::Unsupported, res;
  if (vals[kBrs].b || vals[kEsi].b) return res.reject = WireReject::BadValue, res;  // FD-only bits on a classic frame
  if (is(kDlc, Kind::NegInt) || vals[kDlc].u > kMaxDataBytes) return res.reject = WireReject::BadValue, res;
  const uint64_t dlc = vals[kDlc].u;
  const std::size_t n = vals[kData].len;
  if (remote ? n != 0 : n != dlc) return res.reject = WireReject::BadValue, res;
  CanFrame& f = res.frame.frame;
  f.id = static_cast<uint32_t>(vals[kId].u);
  f.extended = ext;
  f.remote = remote;
  f.dlc = static_cast<uint8_t>(dlc);
  std::memcpy(f.data.data(), vals[kData].bytes, n);
  res.frame.timestamp = t;
  return res;
}

}  // namespace asv::legbus
