// Authenticated commands (common/src/command_auth.cpp; docs/security.md "Authenticated commands"): HMAC-SHA256
// against RFC 4231 and an envelope signed by Python's hmac (asvctl.lcm_tools.command_auth), the key file, the
// replay window, the verifier's refusals and the gate's rate-limited EVENTs.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "asv/command_auth.hpp"
#include "asv/driver_command_t.hpp"

namespace asv {
namespace {

std::string hex(const uint8_t* p, std::size_t n) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) s += d[p[i] >> 4], s += d[p[i] & 15];
  return s;
}
std::vector<uint8_t> bytes(const std::string& s) { return {s.begin(), s.end()}; }
std::string hmac_hex(const std::vector<uint8_t>& key, const std::vector<uint8_t>& data) {
  const Digest d = hmac_sha256(key.data(), key.size(), data.data(), data.size());
  return hex(d.data(), d.size());
}

// RFC 4231 section 4: test cases 1, 2, 3, 4, 6 and 7 (5 is a truncated tag)
TEST(CommandAuth, HmacSha256MatchesRfc4231) {
  EXPECT_EQ(hmac_hex(std::vector<uint8_t>(20, 0x0b), bytes("Hi There")),
            "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7");
  EXPECT_EQ(hmac_hex(bytes("Jefe"), bytes("what do ya want for nothing?")),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
  EXPECT_EQ(hmac_hex(std::vector<uint8_t>(20, 0xaa), std::vector<uint8_t>(50, 0xdd)),
            "773ea91e36800e46854db8ebd09181a72959098b3ef8c122d9635514ced565fe");
  std::vector<uint8_t> k4;
  for (int i = 1; i <= 25; ++i) k4.push_back(static_cast<uint8_t>(i));
  EXPECT_EQ(hmac_hex(k4, std::vector<uint8_t>(50, 0xcd)),
            "82558a389a443c0ea4cc819899f2083a85f0faa3e578f8077a2e3ff46729665b");
  const std::vector<uint8_t> big(131, 0xaa);
  EXPECT_EQ(hmac_hex(big, bytes("Test Using Larger Than Block-Size Key - Hash Key First")),
            "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54");
  EXPECT_EQ(hmac_hex(big, bytes("This is a test using a larger than block-size key and a larger than block-size "
                                "data. The key needs to be hashed before being used by the HMAC algorithm.")),
            "9b09ffa71b942fcb27635fbcd5b0e944bfdc63644f0713938a7f51535c3a35e2");
}

std::vector<uint8_t> key_bytes() {
  std::vector<uint8_t> k;
  for (int i = 0; i < 32; ++i) k.push_back(static_cast<uint8_t>(i));
  return k;
}

// Made by Python (hmac, hashlib; build/lcmgen's signed_command_t):
//   command_auth.envelope(bytes(range(32)), "drive", 1765000000123456789, 7, "DRIVER_COMMAND",
//                         bytes([1, 2, 3, 250, 251]), utime_us=1765000000123456)
TEST(CommandAuth, EnvelopeMatchesPythonsSigner) {
  const CommandKey key = CommandKey::from_bytes(key_bytes());
  EXPECT_EQ(hex(key.id.data(), key.id.size()), "630dcd2966c43366");
  const signed_command_t env =
      sign_command(key, "drive", 1765000000123456789LL, 7, "DRIVER_COMMAND", {1, 2, 3, 250, 251}, 1765000000123456LL);
  EXPECT_EQ(hex(env.tag, 32), "9c4fad670e96e6b805265fd1da9bf43d0a1710eceb758e375d3bbd6697ff3405");
  std::vector<uint8_t> buf(static_cast<std::size_t>(env.getEncodedSize()));
  env.encode(buf.data(), 0, static_cast<int>(buf.size()));
  EXPECT_EQ(buf.size(), 137u);
  EXPECT_EQ(hex(buf.data(), buf.size()),
            "c86831a4f7b390310006454216093240647269766500000000000000000000000000000000000000187e8a2613ec4d1500000000"
            "00000007630dcd2966c433664452495645525f434f4d4d414e440000000000000000000000000000000000000000000501020"
            "3fafb9c4fad670e96e6b805265fd1da9bf43d0a1710eceb758e375d3bbd6697ff3405");
}

TEST(CommandAuth, KeyFormats) {
  const std::string h = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f";
  EXPECT_EQ(parse_command_key(h, "k").secret, key_bytes());
  EXPECT_EQ(parse_command_key("  " + h + "\n", "k").secret, key_bytes());  // whitespace around it
  EXPECT_EQ(parse_command_key("000102030405060708090A0B0C0D0E0F101112131415161718191A1B1C1D1E1F", "k").secret,
            key_bytes());
  // raw: 32 bytes that are not all hex digits
  const std::string raw(reinterpret_cast<const char*>(key_bytes().data()), 32);
  EXPECT_EQ(parse_command_key(raw, "k").secret, key_bytes());
  try {
    parse_command_key(h.substr(0, 62), "command key F");
    FAIL() << "31 bytes accepted";
  } catch (const CommandKeyError& e) {
    EXPECT_NE(std::string(e.what()).find("command key F: 62 hex digits are 31 bytes"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_command_key("too short", "k"), CommandKeyError);
  EXPECT_THROW(parse_command_key("", "k"), CommandKeyError);
}

TEST(CommandAuth, KeyFileModeIsChecked) {
  const std::string path = ::testing::TempDir() + "asv_command_key_" + std::to_string(::getpid());
  {
    std::ofstream f(path);
    f << "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f\n";
  }
  ::chmod(path.c_str(), 0644);
  try {
    load_command_key(path);
    FAIL() << "a world-readable key accepted";
  } catch (const CommandKeyError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("mode 0644"), std::string::npos) << w;
    EXPECT_NE(w.find("chmod 600 " + path), std::string::npos) << w;
  }
  ::chmod(path.c_str(), 0640);
  EXPECT_THROW(load_command_key(path), CommandKeyError);  // the group may read it
  ::chmod(path.c_str(), 0600);
  EXPECT_EQ(load_command_key(path).secret, key_bytes());
  ::chmod(path.c_str(), 0400);
  EXPECT_EQ(load_command_key(path).secret, key_bytes());
  std::remove(path.c_str());
  try {
    load_command_key(path);
    FAIL();
  } catch (const CommandKeyError& e) {
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
  std::shared_ptr<const CommandKey> k;
  EXPECT_TRUE(load_command_key_option("", "test", k));
  EXPECT_EQ(k, nullptr);
  EXPECT_FALSE(load_command_key_option(path, "test", k));
}

TEST(CommandAuth, ReplayWindow) {
  ReplayWindow w(3);
  EXPECT_TRUE(w.fresh("drive", 100, 1));
  w.take("drive", 100, 1);
  EXPECT_FALSE(w.fresh("drive", 100, 1));  // the same again
  EXPECT_FALSE(w.fresh("drive", 100, 0));  // older
  EXPECT_TRUE(w.fresh("drive", 100, 5));   // gaps are fine
  w.take("drive", 100, 5);
  EXPECT_FALSE(w.fresh("drive", 100, 4));
  EXPECT_TRUE(w.fresh("drive", 200, 1));  // a restarted sender: a newer epoch starts at 1
  w.take("drive", 200, 1);
  EXPECT_FALSE(w.fresh("drive", 100, 6));    // the old epoch is closed
  EXPECT_TRUE(w.fresh("asv fault", 50, 1));  // per source
  // bounded: the source heard least recently goes
  w.take("a", 1, 1);
  w.take("b", 1, 1);
  w.take("c", 1, 1);
  EXPECT_EQ(w.size(), 3u);
  EXPECT_TRUE(w.fresh("drive", 200, 1));  // forgotten
  EXPECT_FALSE(w.fresh("c", 1, 1));
}

driver_command_t command(int64_t seq) {
  driver_command_t c{};
  c.seq = seq;
  set_text(c.source, "drive");
  c.gait = driver_command_t::GAIT_WAVE;
  c.vx = 0.2;
  return c;
}

TEST(CommandAuth, VerifierRefusesWhatItMust) {
  const CommandKey key = CommandKey::from_bytes(key_bytes());
  std::vector<uint8_t> other_bytes(32, 0x5a);
  const CommandKey other = CommandKey::from_bytes(other_bytes);
  const int64_t now = 1765000000000000LL, epoch = 1765000000000000000LL;
  CommandVerifier v(key);
  std::string why;
  auto signed_at = [&](const CommandKey& k, int64_t e, int64_t seq, int64_t utime) {
    return sign_message(k, "drive", e, seq, "DRIVER_COMMAND", command(seq), utime);
  };
  const signed_command_t ok = signed_at(key, epoch, 1, now);
  EXPECT_EQ(v.verify(ok, "DRIVER_COMMAND", now, &why), AuthResult::kOk) << why;
  EXPECT_EQ(v.verify(ok, "DRIVER_COMMAND", now, &why), AuthResult::kReplay);  // the same again
  EXPECT_NE(why.find("seq 1 is not newer"), std::string::npos) << why;
  EXPECT_EQ(v.verify(signed_at(key, epoch, 2, now), "DRIVER_COMMAND", now, &why), AuthResult::kOk) << why;
  // a payload changed after signing: its tag no longer verifies
  signed_command_t t = signed_at(key, epoch, 3, now);
  t.payload[t.payload.size() - 1] ^= 1;
  EXPECT_EQ(v.verify(t, "DRIVER_COMMAND", now, &why), AuthResult::kBadTag);
  t = signed_at(key, epoch, 3, now);
  t.seq = 4;  // every field is covered
  EXPECT_EQ(v.verify(t, "DRIVER_COMMAND", now, &why), AuthResult::kBadTag);
  t = signed_at(key, epoch, 3, now);
  t.tag[0] ^= 0x80;
  EXPECT_EQ(v.verify(t, "DRIVER_COMMAND", now, &why), AuthResult::kBadTag);
  // another key: its key id; with our key id written in, the tag fails
  t = signed_at(other, epoch, 3, now);
  EXPECT_EQ(v.verify(t, "DRIVER_COMMAND", now, &why), AuthResult::kUnknownKey);
  std::copy(key.id.begin(), key.id.end(), reinterpret_cast<uint8_t*>(t.key_id));
  EXPECT_EQ(v.verify(t, "DRIVER_COMMAND", now, &why), AuthResult::kBadTag);
  // malformed: another channel, a length that is not the payload's, seq 0
  EXPECT_EQ(v.verify(signed_at(key, epoch, 3, now), "FAULT_INJECT", now, &why), AuthResult::kMalformed);
  EXPECT_NE(why.find("carries channel 'DRIVER_COMMAND', not FAULT_INJECT"), std::string::npos) << why;
  t = signed_at(key, epoch, 3, now);
  t.length += 1;
  EXPECT_EQ(v.verify(t, "DRIVER_COMMAND", now, &why), AuthResult::kMalformed);
  EXPECT_EQ(v.verify(signed_at(key, epoch, 0, now), "DRIVER_COMMAND", now, &why), AuthResult::kMalformed);
  t = signed_at(key, epoch, 3, now);
  for (auto& c : t.source) c = 'x';
  EXPECT_EQ(v.verify(t, "DRIVER_COMMAND", now, &why), AuthResult::kMalformed);
  // too old, too far ahead (10 s either way)
  EXPECT_EQ(v.verify(signed_at(key, epoch, 3, now - 10000001), "DRIVER_COMMAND", now, &why), AuthResult::kOld);
  EXPECT_EQ(v.verify(signed_at(key, epoch, 3, now + 10000001), "DRIVER_COMMAND", now, &why), AuthResult::kOld);
  EXPECT_EQ(v.verify(signed_at(key, epoch, 3, now - 9000000), "DRIVER_COMMAND", now, &why), AuthResult::kOk) << why;
  // a restarted sender: a newer epoch from seq 1; then the old epoch is a replay, even with a higher seq
  EXPECT_EQ(v.verify(signed_at(key, epoch + 1, 1, now), "DRIVER_COMMAND", now, &why), AuthResult::kOk) << why;
  EXPECT_EQ(v.verify(signed_at(key, epoch, 99, now), "DRIVER_COMMAND", now, &why), AuthResult::kReplay);
  // the reasons of INPUT_REJECTIONS
  EXPECT_EQ(rejection_reason(AuthResult::kUnsigned), input_rejections_t::REASON_UNSIGNED);
  EXPECT_EQ(rejection_reason(AuthResult::kBadTag), input_rejections_t::REASON_BAD_TAG);
  EXPECT_EQ(rejection_reason(AuthResult::kUnknownKey), input_rejections_t::REASON_BAD_TAG);
  EXPECT_EQ(rejection_reason(AuthResult::kMalformed), input_rejections_t::REASON_BAD_TAG);
  EXPECT_EQ(rejection_reason(AuthResult::kReplay), input_rejections_t::REASON_REPLAY);
  EXPECT_EQ(rejection_reason(AuthResult::kOld), input_rejections_t::REASON_REPLAY);
}

TEST(CommandAuth, TagsAreComparedInConstantTime) {
  uint8_t a[32] = {}, b[32] = {};
  EXPECT_TRUE(digests_equal(a, b, 32));
  b[31] = 1;
  EXPECT_FALSE(digests_equal(a, b, 32));
  // the source compares tags and key ids with CRYPTO_memcmp only (no early-exit memcmp / ==)
  std::ifstream f(std::string(ASV_SOURCE_DIR) + "/common/src/command_auth.cpp");
  std::stringstream s;
  s << f.rdbuf();
  const std::string src = s.str();
  ASSERT_FALSE(src.empty());
  EXPECT_NE(src.find("CRYPTO_memcmp(a, b, n)"), std::string::npos);
  std::size_t memcmps = 0;
  for (std::size_t p = src.find("memcmp("); p != std::string::npos; p = src.find("memcmp(", p + 1)) ++memcmps;
  EXPECT_EQ(memcmps, 1u);  // that one
  EXPECT_EQ(src.find("env.tag =="), std::string::npos);
}

TEST(CommandAuth, GateCountsAndRateLimitsItsEvents) {
  auto key = std::make_shared<const CommandKey>(CommandKey::from_bytes(key_bytes()));
  MessageCounters counters;
  std::vector<std::string> events;
  int64_t now = 1765000000000000LL;
  CommandGate gate(
      key, counters, [&](const std::string& t) { events.push_back(t); }, [&] { return now; });
  // 1,000 unsigned in 0.5 s: one EVENT
  for (int i = 0; i < 1000; ++i) {
    gate.refuse_unsigned("DRIVER_COMMAND", "intruder");
    now += 500;
  }
  ASSERT_EQ(events.size(), 1u);
  EXPECT_NE(events[0].find("DRIVER_COMMAND from 'intruder' refused (unsigned)"), std::string::npos) << events[0];
  EXPECT_NE(events[0].find("DRIVER_COMMAND_SIGNED"), std::string::npos) << events[0];
  // another reason has its own budget
  driver_command_t out;
  signed_command_t bad = sign_message(*key, "drive", 1, 1, "DRIVER_COMMAND", command(1), now);
  bad.tag[5] ^= 1;
  EXPECT_FALSE(gate.open(bad, "DRIVER_COMMAND", out));
  ASSERT_EQ(events.size(), 2u);
  EXPECT_NE(events[1].find("refused (bad tag)"), std::string::npos) << events[1];
  // a second later the next unsigned one is reported with the count of those not reported
  now += 1000000;
  gate.refuse_unsigned("DRIVER_COMMAND", "intruder");
  ASSERT_EQ(events.size(), 3u);
  EXPECT_NE(events[2].find("[999 more since the last such EVENT]"), std::string::npos) << events[2];
  EXPECT_EQ(counters.rejected, 1002);
  EXPECT_EQ(counters.reason[input_rejections_t::REASON_UNSIGNED], 1001);
  EXPECT_EQ(counters.reason[input_rejections_t::REASON_BAD_TAG], 1);
  EXPECT_EQ(gate.refused(AuthResult::kUnsigned), 1001);
  // a good one opens to the inner message, once
  const signed_command_t good = sign_message(*key, "drive", 1, 2, "DRIVER_COMMAND", command(2), now);
  ASSERT_TRUE(gate.open(good, "DRIVER_COMMAND", out));
  EXPECT_EQ(out.seq, 2);
  EXPECT_DOUBLE_EQ(out.vx, 0.2);
  EXPECT_EQ(get_text(out.source), "drive");
  EXPECT_FALSE(gate.open(good, "DRIVER_COMMAND", out));
  EXPECT_EQ(counters.reason[input_rejections_t::REASON_REPLAY], 1);
  // a signed payload that is not the channel's type: malformed
  const signed_command_t junk = sign_command(*key, "drive", 1, 3, "DRIVER_COMMAND", {1, 2, 3}, now);
  EXPECT_FALSE(gate.open(junk, "DRIVER_COMMAND", out));
  EXPECT_EQ(gate.refused(AuthResult::kMalformed), 1);
  EXPECT_EQ(gate.accepted(), 1);
}

}  // namespace
}  // namespace asv
