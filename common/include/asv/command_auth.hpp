// Authenticated commands (docs/security.md "Authenticated commands"): with a command key the receivers of
// DRIVER_COMMAND (the supervisor), FAULT_INJECT (the legs) and CAN_FAULT_INJECT (asv_vehicle, which runs the
// actuator boards) take them only inside a signed envelope (signed_command_t) on DRIVER_COMMAND_SIGNED,
// FAULT_INJECT_SIGNED, CAN_FAULT_INJECT_SIGNED: an HMAC-SHA256 tag (OpenSSL libcrypto) under the shared key, a
// sequence number that rises per (source, epoch) and a sender epoch that a restarted sender makes larger.
// The key, signing and verification, the replay window: pure (the caller passes the time). CommandGate and
// subscribe_command() put them in front of a node's handler, one call per channel.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "asv/input_rejections_t.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/signed_command_t.hpp"

namespace asv {

constexpr std::size_t kMinCommandKeyBytes = 32;        // a key has at least 256 random bits
constexpr std::size_t kMaxCommandKeyFileBytes = 4096;  // a longer key file is not a key file
constexpr int32_t kMaxSignedPayload = 4096;            // signed_command_t.length at most this
constexpr int64_t kMaxCommandAgeUs = 10000000;         // an envelope older (or further ahead) than 10 s is refused

class CommandKeyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

using Digest = std::array<uint8_t, 32>;
using KeyId = std::array<uint8_t, 8>;

struct CommandKey {
  std::vector<uint8_t> secret;
  KeyId id{};  // the first 8 bytes of SHA-256(secret): signed_command_t.key_id
  // Throws CommandKeyError when `secret` is shorter than kMinCommandKeyBytes.
  static CommandKey from_bytes(std::vector<uint8_t> secret);
};

// The contents of a key file (`what` names it in errors): hex (only hex digits, even count, at least 64, with
// whitespace around them) or else raw bytes (at least 32). Throws CommandKeyError.
CommandKey parse_command_key(const std::string& contents, const std::string& what);
// A key file: a regular file that neither its group nor others may read or write (mode 0600 or 0400), at most
// kMaxCommandKeyFileBytes, in parse_command_key's format. Throws CommandKeyError naming the file and the fix.
CommandKey load_command_key(const std::string& path);
// `--command-key FILE` of a node (empty: none): the key in `out` (nullptr without one); false with the reason
// printed as `me`'s log line (the caller exits 2).
bool load_command_key_option(const std::string& path, const std::string& me, std::shared_ptr<const CommandKey>& out);

Digest sha256(const uint8_t* data, std::size_t n);
Digest hmac_sha256(const uint8_t* key, std::size_t key_len, const uint8_t* data, std::size_t n);
// Constant-time comparison (OpenSSL's CRYPTO_memcmp): the time does not tell how many bytes agree.
bool digests_equal(const uint8_t* a, const uint8_t* b, std::size_t n);

// The tag of an envelope: HMAC-SHA256 under `key` of its LCM encoding with `tag` set to zero bytes.
Digest command_tag(const CommandKey& key, const signed_command_t& env);
// The channel that carries `channel`'s messages signed: channel + "_SIGNED".
std::string signed_channel(const std::string& channel);

// An envelope of `payload` (an encoded message of `channel`), tagged.
signed_command_t sign_command(const CommandKey& key, const std::string& source, int64_t epoch, int64_t seq,
                              const std::string& channel, const std::vector<uint8_t>& payload, int64_t utime_us);
template <class Msg>
signed_command_t sign_message(const CommandKey& key, const std::string& source, int64_t epoch, int64_t seq,
                              const std::string& channel, const Msg& msg, int64_t utime_us) {
  std::vector<uint8_t> buf(static_cast<std::size_t>(msg.getEncodedSize()));
  msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return sign_command(key, source, epoch, seq, channel, buf, utime_us);
}

// Why an envelope (or a plain command) is refused.
enum class AuthResult { kOk, kUnsigned, kMalformed, kUnknownKey, kBadTag, kOld, kReplay };
const char* to_string(AuthResult r);
// input_rejections_t.REASON_*: UNSIGNED; BAD_TAG (bad tag, another key, malformed); REPLAY (old sequence or
// epoch, too old or too far ahead).
int rejection_reason(AuthResult r);

// Per source the newest epoch and the last sequence number taken in it: an envelope is new when its epoch is
// newer, or the same with a higher sequence number (strictly rising; gaps are fine). At most `max_sources`
// sources (the one heard least recently goes; only verified envelopes enter).
class ReplayWindow {
 public:
  explicit ReplayWindow(std::size_t max_sources = 64) : max_(max_sources) {}
  bool fresh(const std::string& source, int64_t epoch, int64_t seq) const;
  void take(const std::string& source, int64_t epoch, int64_t seq);
  std::size_t size() const { return last_.size(); }

 private:
  struct Last {
    int64_t epoch = 0, seq = 0;
    uint64_t used = 0;
  };
  std::size_t max_;
  uint64_t uses_ = 0;
  std::map<std::string, Last> last_;
};

// Checks an envelope for inner channel `channel`, in this order: well formed (NUL-terminated texts, the
// channel, 0 <= length <= kMaxSignedPayload == payload size, seq >= 1, epoch > 0), the key id, the tag (in
// constant time), the age against `now_us` (at most kMaxCommandAgeUs either way), the replay window. kOk: the
// window has taken it. `why` (optional) says what was wrong.
class CommandVerifier {
 public:
  explicit CommandVerifier(CommandKey key, int64_t max_age_us = kMaxCommandAgeUs)
      : key_(std::move(key)), max_age_us_(max_age_us) {}
  AuthResult verify(const signed_command_t& env, const std::string& channel, int64_t now_us, std::string* why);
  const CommandKey& key() const { return key_; }

 private:
  CommandKey key_;
  int64_t max_age_us_;
  ReplayWindow window_;
};

// A node's gate: verifies envelopes, refuses plain commands, counts every refusal in the node's counters
// (REASON_UNSIGNED, REASON_BAD_TAG, REASON_REPLAY: INPUT_REJECTIONS) and per AuthResult, and reports it in an
// EVENT through `event`: at most one per reason per second, each with the count of those not reported since.
class CommandGate {
 public:
  using Clock = std::function<int64_t()>;
  using Event = std::function<void(const std::string& text)>;
  CommandGate(std::shared_ptr<const CommandKey> key, MessageCounters& counters, Event event, Clock wall);
  // A plain message on `channel` (from `source`): refused.
  void refuse_unsigned(const std::string& channel, const std::string& source);
  // `env` opened into `out` (strictly decoded) when it verifies for `channel`; else refused.
  template <class Msg>
  bool open(const signed_command_t& env, const std::string& channel, Msg& out) {
    std::string why;
    AuthResult r = verifier_.verify(env, channel, wall_(), &why);
    if (r == AuthResult::kOk) {
      bool ok = false;
      try {
        ok = out.decode(env.payload.data(), 0, env.length) == env.length;
      } catch (...) {
      }
      if (ok) return ++accepted_, true;
      r = AuthResult::kMalformed;
      why = "the payload is not a " + channel + " message";
    }
    refuse(r, channel, get_text(env.source), why);
    return false;
  }
  int64_t accepted() const { return accepted_; }
  int64_t refused(AuthResult r) const { return refused_[static_cast<std::size_t>(r)]; }
  int64_t events() const { return events_; }

 private:
  void refuse(AuthResult r, const std::string& channel, const std::string& source, const std::string& why);
  static constexpr std::size_t kResults = 7;
  MessageCounters& counters_;
  Event event_;
  Clock wall_;
  CommandVerifier verifier_;
  int64_t accepted_ = 0, events_ = 0;
  std::array<int64_t, kResults> refused_{};
  std::array<int64_t, kResults> last_event_us_{};
  std::array<int64_t, kResults> suppressed_{};
};

// The subscription of a command channel (`Msg` has a `source` text): without a gate the plain channel goes to
// `handler` as before; with one, plain messages are refused (those for which `mine` is true: a leg counts only
// its own) and `channel`_SIGNED envelopes that open go to `handler`.
template <class Msg>
void subscribe_command(Subscriptions& subs, CommandGate* gate, const std::string& channel,
                       std::function<void(const Msg&)> handler, std::function<bool(const Msg&)> mine = {}) {
  if (!gate) {
    subs.on<Msg>(channel, [h = std::move(handler)](const Msg& m, const std::string&) { h(m); });
    return;
  }
  subs.on<Msg>(channel, [gate, channel, mine](const Msg& m, const std::string&) {
    if (!mine || mine(m)) gate->refuse_unsigned(channel, get_text(m.source));
  });
  subs.on<signed_command_t>(signed_channel(channel),
                            [gate, channel, h = std::move(handler)](const signed_command_t& e, const std::string&) {
                              Msg m;
                              if (gate->open(e, channel, m)) h(m);
                            });
}

}  // namespace asv
