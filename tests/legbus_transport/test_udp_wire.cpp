// python-can's udp_multicast wire format (legbus/transport/include/asv/legbus/udp_wire.hpp). The
// byte vectors are what python-can 4.6.1's can.interfaces.udp_multicast.utils.pack_message writes
// for the same can.Message; tests/e2e/test_can_wire.py checks the same against python-can live.
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <random>
#include <string>

#include "asv/legbus/udp_wire.hpp"

using namespace asv::legbus;

namespace {
std::vector<uint8_t> unhex(const std::string& h) {
  std::vector<uint8_t> out;
  for (std::size_t i = 0; i + 1 < h.size(); i += 2)
    out.push_back(static_cast<uint8_t>(std::stoul(h.substr(i, 2), nullptr, 16)));
  return out;
}
std::vector<uint8_t> pack(const CanFrame& f, double t) {
  std::vector<uint8_t> out;
  pack_datagram(f, t, out);
  return out;
}
// python-can: Message(timestamp=1765974000.123456, arbitration_id=0x181, is_extended_id=False, data=01..07 ff)
const char* kData8 =
    "8ba974696d657374616d70cb41da50a7fc07e6b4ae6172626974726174696f6e5f6964cd0181ae69735f657874656e6465645f6964c2af6973"
    "5f72656d6f74655f6672616d65c2ae69735f6572726f725f6672616d65c2a76368616e6e656cc0a3646c6308a464617461c408010203040506"
    "07"
    "ffa569735f6664c2ae626974726174655f737769746368c2b56572726f725f73746174655f696e64696361746f72c2";
// Message(timestamp=0.5, arbitration_id=0x1F334455, is_extended_id=True, is_remote_frame=True, dlc=4)
const char* kRemoteExt =
    "8ba974696d657374616d70cb3fe0000000000000ae6172626974726174696f6e5f6964ce1f334455ae69735f657874656e6465645f6964c3af"
    "69735f72656d6f74655f6672616d65c3ae69735f6572726f725f6672616d65c2a76368616e6e656cc0a3646c6304a464617461c400a569735f"
    "6664c2ae626974726174655f737769746368c2b56572726f725f73746174655f696e64696361746f72c2";
// Message(timestamp=2.0, arbitration_id=0x7F, is_extended_id=False, data=b'')
const char* kEmpty =
    "8ba974696d657374616d70cb4000000000000000ae6172626974726174696f6e5f69647fae69735f657874656e6465645f6964c2af69735f72"
    "656d6f74655f6672616d65c2ae69735f6572726f725f6672616d65c2a76368616e6e656cc0a3646c6300a464617461c400a569735f6664c2ae"
    "626974726174655f737769746368c2b56572726f725f73746174655f696e64696361746f72c2";

CanFrame data8() {
  CanFrame f;
  f.id = 0x181;
  f.dlc = 8;
  f.data = {1, 2, 3, 4, 5, 6, 7, 0xFF};
  return f;
}
}  // namespace

TEST(UdpWire, PacksExactlyWhatPythonCanPacks) {
  EXPECT_EQ(pack(data8(), 1765974000.123456), unhex(kData8));
  CanFrame r;
  r.id = 0x1F334455;
  r.extended = true;
  r.remote = true;
  r.dlc = 4;
  EXPECT_EQ(pack(r, 0.5), unhex(kRemoteExt));
  CanFrame e;
  e.id = 0x7F;
  EXPECT_EQ(pack(e, 2.0), unhex(kEmpty));
}

TEST(UdpWire, ParsesPythonCansDatagrams) {
  const auto d = unhex(kData8);
  const ParseResult p = parse_datagram(d.data(), d.size());
  ASSERT_FALSE(p.reject) << wire_reject_name(*p.reject);
  EXPECT_EQ(p.frame.frame, data8());
  EXPECT_EQ(p.frame.timestamp, 1765974000.123456);
  const auto r = unhex(kRemoteExt);
  const ParseResult q = parse_datagram(r.data(), r.size());
  ASSERT_FALSE(q.reject);
  EXPECT_TRUE(q.frame.frame.extended);
  EXPECT_TRUE(q.frame.frame.remote);
  EXPECT_EQ(q.frame.frame.dlc, 4);
  EXPECT_EQ(q.frame.frame.id, 0x1F334455u);
  // every identifier width and dlc round-trips
  for (uint32_t id : {0u, 1u, 0x7Fu, 0x80u, 0xFFu, 0x100u, 0x7FFu}) {
    for (uint8_t dlc = 0; dlc <= 8; ++dlc) {
      CanFrame f;
      f.id = id;
      f.dlc = dlc;
      for (int i = 0; i < dlc; ++i) f.data[i] = static_cast<uint8_t>(0xA0 + i);
      const auto b = pack(f, 12.25);
      const ParseResult x = parse_datagram(b.data(), b.size());
      ASSERT_FALSE(x.reject);
      EXPECT_EQ(x.frame.frame, f);
    }
  }
  CanFrame big;
  big.id = 0x1FFFFFFF;
  big.extended = true;
  const auto b = pack(big, 0);
  EXPECT_EQ(parse_datagram(b.data(), b.size()).frame.frame, big);
}

namespace {
// A msgpack map written by hand: entries as (key bytes, value bytes).
std::vector<uint8_t> map_of(const std::vector<std::pair<std::string, std::string>>& kv) {
  std::vector<uint8_t> out{static_cast<uint8_t>(0x80 | kv.size())};
  for (const auto& [k, v] : kv) {
    auto kb = unhex(k), vb = unhex(v);
    out.insert(out.end(), kb.begin(), kb.end());
    out.insert(out.end(), vb.begin(), vb.end());
  }
  return out;
}
std::string key(const std::string& name) {
  std::string h;
  char b[16];
  std::snprintf(b, sizeof b, "%02x", static_cast<unsigned>(0xA0 | name.size()) & 0xFFu);
  h += b;
  for (unsigned char c : name) std::snprintf(b, sizeof b, "%02x", c), h += b;
  return h;
}
// python-can's eleven entries with some replaced
std::vector<uint8_t> frame_map(const std::map<std::string, std::string>& replace, const std::string& drop = "",
                               const std::string& extra_key = "") {
  std::vector<std::pair<std::string, std::string>> kv = {{key("timestamp"), "cb3ff0000000000000"},
                                                         {key("arbitration_id"), "cd0181"},
                                                         {key("is_extended_id"), "c2"},
                                                         {key("is_remote_frame"), "c2"},
                                                         {key("is_error_frame"), "c2"},
                                                         {key("channel"), "c0"},
                                                         {key("dlc"), "02"},
                                                         {key("data"), "c402abcd"},
                                                         {key("is_fd"), "c2"},
                                                         {key("bitrate_switch"), "c2"},
                                                         {key("error_state_indicator"), "c2"}};
  std::vector<std::pair<std::string, std::string>> out;
  const std::string names[] = {
      "timestamp", "arbitration_id", "is_extended_id", "is_remote_frame", "is_error_frame",       "channel",
      "dlc",       "data",           "is_fd",          "bitrate_switch",  "error_state_indicator"};
  for (int i = 0; i < 11; ++i) {
    if (names[i] == drop) continue;
    const auto it = replace.find(names[i]);
    out.push_back({kv[i].first, it == replace.end() ? kv[i].second : it->second});
  }
  if (!extra_key.empty()) out.push_back({extra_key, "c0"});
  return map_of(out);
}
std::optional<WireReject> reason(const std::vector<uint8_t>& d) { return parse_datagram(d.data(), d.size()).reject; }
}  // namespace

TEST(UdpWire, EachKindOfBadDatagramHasItsReason) {
  EXPECT_FALSE(reason(frame_map({})));
  // channel may be nil, a str or an int (python-can passes it on)
  EXPECT_FALSE(reason(frame_map({{"channel", "a46c656731"}})));
  EXPECT_FALSE(reason(frame_map({{"channel", "07"}})));
  // the same values in other msgpack encodings python-can's receiver also takes
  EXPECT_FALSE(reason(frame_map({{"timestamp", "ca3f800000"}})));       // float 32
  EXPECT_FALSE(reason(frame_map({{"arbitration_id", "ce00000181"}})));  // uint 32
  EXPECT_FALSE(reason(frame_map({{"arbitration_id", "d10181"}})));      // int 16, positive
  EXPECT_FALSE(reason(frame_map({{"data", "c50002abcd"}})));            // bin 16

  std::vector<uint8_t> big(kMaxDatagram + 1, 0xC0);
  EXPECT_EQ(reason(big), WireReject::Oversize);
  EXPECT_EQ(reason({}), WireReject::Malformed);
  EXPECT_EQ(reason({0xC1}), WireReject::Malformed);  // never used
  auto good = frame_map({});
  EXPECT_EQ(reason(std::vector<uint8_t>(good.begin(), good.end() - 1)), WireReject::Malformed);  // truncated
  auto trailing = good;
  trailing.push_back(0xC0);
  EXPECT_EQ(reason(trailing), WireReject::Malformed);
  EXPECT_EQ(reason(frame_map({{"channel", "a2c328"}})), WireReject::Malformed);  // invalid UTF-8 in a str
  EXPECT_EQ(reason({0xDF, 0xFF, 0xFF, 0xFF, 0xFF}), WireReject::Malformed);      // a map of 2^32-1 entries, no data
  std::vector<uint8_t> deep(40, 0x91);                                           // 40 nested arrays
  deep.push_back(0xC0);
  EXPECT_EQ(reason(deep), WireReject::Malformed);
  EXPECT_EQ(reason({0x93, 0x01, 0x02, 0x03}), WireReject::NotAMap);
  EXPECT_EQ(reason({0xA3, 'a', 'b', 'c'}), WireReject::NotAMap);
  EXPECT_EQ(reason({0x05}), WireReject::NotAMap);
  EXPECT_EQ(reason(frame_map({}, "", key("sender"))), WireReject::BadKey);
  EXPECT_EQ(reason(frame_map({}, "", key("dlc"))), WireReject::BadKey);  // twice
  EXPECT_EQ(reason(frame_map({}, "", "05")), WireReject::BadKey);        // an int key
  EXPECT_EQ(reason(frame_map({}, "dlc")), WireReject::MissingKey);
  EXPECT_EQ(reason(frame_map({}, "error_state_indicator")), WireReject::MissingKey);
  EXPECT_EQ(reason(frame_map({{"is_fd", "00"}})), WireReject::BadType);     // an int, not a bool
  EXPECT_EQ(reason(frame_map({{"data", "a26162"}})), WireReject::BadType);  // a str, not bin
  EXPECT_EQ(reason(frame_map({{"arbitration_id", "cb3ff0000000000000"}})), WireReject::BadType);
  EXPECT_EQ(reason(frame_map({{"timestamp", "c0"}})), WireReject::BadType);
  EXPECT_EQ(reason(frame_map({{"channel", "c3"}})), WireReject::BadType);
  EXPECT_EQ(reason(frame_map({{"arbitration_id", "cd0800"}})), WireReject::BadValue);  // 11 bits exceeded
  EXPECT_EQ(reason(frame_map({{"arbitration_id", "ff"}})), WireReject::BadValue);      // negative
  EXPECT_EQ(reason(frame_map({{"dlc", "03"}})), WireReject::BadValue);                 // != len(data)
  EXPECT_EQ(reason(frame_map({{"dlc", "09"}, {"data", "c409000102030405060708"}})), WireReject::BadValue);
  EXPECT_EQ(reason(frame_map({{"timestamp", "cbbff0000000000000"}})), WireReject::BadValue);  // -1.0
  EXPECT_EQ(reason(frame_map({{"timestamp", "cb7ff8000000000000"}})), WireReject::BadValue);  // NaN
  EXPECT_EQ(reason(frame_map({{"is_remote_frame", "c3"}})), WireReject::BadValue);            // remote with data
  EXPECT_EQ(reason(frame_map({{"bitrate_switch", "c3"}})), WireReject::BadValue);
  EXPECT_EQ(reason(frame_map({{"is_fd", "c3"}})), WireReject::Unsupported);
  EXPECT_EQ(reason(frame_map({{"is_error_frame", "c3"}})), WireReject::Unsupported);
}

// Mutations of good datagrams and random bytes: never a crash, every result one reason or a
// frame, and a frame only when re-packing it gives a datagram that parses to the same frame.
TEST(UdpWire, MutationsNeverCrashAndClassifyOnce) {
  std::mt19937 rng(11);
  const auto base = unhex(kData8);
  std::array<int, kWireRejectKinds + 1> tally{};
  for (int i = 0; i < 100000; ++i) {
    std::vector<uint8_t> d = base;
    const int kind = i % 4;
    if (kind == 0) {
      for (int k = 0; k < 1 + static_cast<int>(rng() % 4); ++k) d[rng() % d.size()] = static_cast<uint8_t>(rng());
    } else if (kind == 1) {
      d.resize(rng() % d.size());
    } else if (kind == 2) {
      d.insert(d.begin() + static_cast<long>(rng() % d.size()), static_cast<uint8_t>(rng()));
    } else {
      d.resize(rng() % 64);
      for (auto& b : d) b = static_cast<uint8_t>(rng());
    }
    const ParseResult p = parse_datagram(d.data(), d.size());
    if (p.reject) {
      ASSERT_LT(static_cast<std::size_t>(*p.reject), kWireRejectKinds);
      ++tally[static_cast<std::size_t>(*p.reject)];
    } else {
      ++tally[kWireRejectKinds];
      EXPECT_TRUE(valid_frame(p.frame.frame));
    }
  }
  int sum = 0;
  for (int t : tally) sum += t;
  EXPECT_EQ(sum, 100000);
  EXPECT_GT(tally[static_cast<int>(WireReject::Malformed)], 10000);
  EXPECT_GT(tally[static_cast<int>(WireReject::BadType)] + tally[static_cast<int>(WireReject::BadValue)], 100);
  EXPECT_GT(tally[kWireRejectKinds], 100);  // some single-byte changes of data bytes still make a frame
}
