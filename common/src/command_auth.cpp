// Authenticated commands: the key file, HMAC-SHA256 (OpenSSL libcrypto), the envelope's tag, the replay window
// and a node's gate (command_auth.hpp; docs/security.md "Authenticated commands").
#include "asv/command_auth.hpp"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <openssl/sha.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

#include "asv/input_checks.hpp"
#include "asv/process.hpp"

namespace asv {

namespace {
using R = input_rejections_t;

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string octal_mode(unsigned m) {
  char b[8];
  std::snprintf(b, sizeof b, "%04o", m & 07777u);
  return b;
}

template <std::size_t N>
std::string field_text(const int8_t (&s)[N]) {
  return get_text(s);
}
}  // namespace

CommandKey CommandKey::from_bytes(std::vector<uint8_t> secret) {
  if (secret.size() < kMinCommandKeyBytes)
    throw CommandKeyError("a command key needs at least " + std::to_string(kMinCommandKeyBytes) + " bytes, got " +
                          std::to_string(secret.size()));
  CommandKey k;
  const Digest d = sha256(secret.data(), secret.size());
  std::copy(d.begin(), d.begin() + k.id.size(), k.id.begin());
  k.secret = std::move(secret);
  return k;
}

CommandKey parse_command_key(const std::string& contents, const std::string& what) {
  std::size_t a = 0, b = contents.size();
  while (a < b && std::isspace(static_cast<unsigned char>(contents[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(contents[b - 1]))) --b;
  bool hex = b > a && (b - a) % 2 == 0;
  for (std::size_t i = a; hex && i < b; ++i) hex = hex_value(contents[i]) >= 0;
  std::vector<uint8_t> bytes;
  if (hex) {
    for (std::size_t i = a; i < b; i += 2)
      bytes.push_back(static_cast<uint8_t>(hex_value(contents[i]) * 16 + hex_value(contents[i + 1])));
    if (bytes.size() < kMinCommandKeyBytes)
      throw CommandKeyError(what + ": " + std::to_string(b - a) + " hex digits are " + std::to_string(bytes.size()) +
                            " bytes; a command key needs at least " + std::to_string(kMinCommandKeyBytes) +
                            " random bytes (64 hex digits; ./asv keygen FILE writes one)");
  } else {
    bytes.assign(contents.begin(), contents.end());
    if (bytes.size() < kMinCommandKeyBytes)
      throw CommandKeyError(what + ": " + std::to_string(bytes.size()) +
                            " bytes (not hex); a command key needs at least " + std::to_string(kMinCommandKeyBytes) +
                            " random bytes, raw or as 64+ hex digits (./asv keygen FILE writes one)");
  }
  return CommandKey::from_bytes(std::move(bytes));
}

CommandKey load_command_key(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw CommandKeyError("command key " + path + ": " + std::strerror(errno) + " (./asv keygen FILE writes one)");
  if (!S_ISREG(st.st_mode)) throw CommandKeyError("command key " + path + ": not a regular file");
  if ((st.st_mode & 077) != 0)
    throw CommandKeyError("command key " + path + ": mode " + octal_mode(st.st_mode) +
                          " lets its group or others read or write it; a command key must be private to its owner "
                          "(chmod 600 " +
                          path + ")");
  if (static_cast<uint64_t>(st.st_size) > kMaxCommandKeyFileBytes)
    throw CommandKeyError("command key " + path + ": " + std::to_string(st.st_size) +
                          " bytes; a key file has at most " + std::to_string(kMaxCommandKeyFileBytes));
  std::ifstream f(path, std::ios::binary);
  if (!f) throw CommandKeyError("command key " + path + ": cannot be read: " + std::strerror(errno));
  const std::string contents((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  return parse_command_key(contents, "command key " + path);
}

bool load_command_key_option(const std::string& path, const std::string& me, std::shared_ptr<const CommandKey>& out) {
  out.reset();
  if (path.empty()) return true;
  try {
    out = std::make_shared<const CommandKey>(load_command_key(path));
  } catch (const CommandKeyError& e) {
    log_line(me, std::string("--command-key: ") + e.what());
    return false;
  }
  return true;
}

Digest sha256(const uint8_t* data, std::size_t n) {
  Digest d{};
  unsigned len = 0;
  EVP_Digest(data, n, d.data(), &len, EVP_sha256(), nullptr);
  return d;
}

Digest hmac_sha256(const uint8_t* key, std::size_t key_len, const uint8_t* data, std::size_t n) {
  Digest d{};
  unsigned len = 0;
  HMAC(EVP_sha256(), key, static_cast<int>(key_len), data, n, d.data(), &len);
  return d;
}

bool digests_equal(const uint8_t* a, const uint8_t* b, std::size_t n) { return CRYPTO_memcmp(a, b, n) == 0; }

Digest command_tag(const CommandKey& key, const signed_command_t& env) {
  signed_command_t m = env;
  std::memset(m.tag, 0, sizeof m.tag);
  std::vector<uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return hmac_sha256(key.secret.data(), key.secret.size(), buf.data(), buf.size());
}

std::string signed_channel(const std::string& channel) { return channel + "_SIGNED"; }

signed_command_t sign_command(const CommandKey& key, const std::string& source, int64_t epoch, int64_t seq,
                              const std::string& channel, const std::vector<uint8_t>& payload, int64_t utime_us) {
  signed_command_t m{};
  m.utime = utime_us;
  set_text(m.source, source);
  m.epoch = epoch;
  m.seq = seq;
  std::copy(key.id.begin(), key.id.end(), reinterpret_cast<uint8_t*>(m.key_id));
  set_text(m.channel, channel);
  m.length = static_cast<int32_t>(payload.size());
  m.payload = payload;
  std::memset(m.tag, 0, sizeof m.tag);
  const Digest t = command_tag(key, m);
  std::memcpy(m.tag, t.data(), t.size());
  return m;
}

const char* to_string(AuthResult r) {
  switch (r) {
    case AuthResult::kOk:
      return "ok";
    case AuthResult::kUnsigned:
      return "unsigned";
    case AuthResult::kMalformed:
      return "malformed envelope";
    case AuthResult::kUnknownKey:
      return "unknown key id";
    case AuthResult::kBadTag:
      return "bad tag";
    case AuthResult::kOld:
      return "too old";
    case AuthResult::kReplay:
      return "replay";
  }
  return "?";
}

int rejection_reason(AuthResult r) {
  switch (r) {
    case AuthResult::kUnsigned:
      return R::REASON_UNSIGNED;
    case AuthResult::kMalformed:
    case AuthResult::kUnknownKey:
    case AuthResult::kBadTag:
      return R::REASON_BAD_TAG;
    case AuthResult::kOld:
    case AuthResult::kReplay:
      return R::REASON_REPLAY;
    case AuthResult::kOk:
      break;
  }
  return R::REASON_OTHER;
}

bool ReplayWindow::fresh(const std::string& source, int64_t epoch, int64_t seq) const {
  const auto it = last_.find(source);
  if (it == last_.end()) return true;
  return epoch > it->second.epoch || (epoch == it->second.epoch && seq > it->second.seq);
}

void ReplayWindow::take(const std::string& source, int64_t epoch, int64_t seq) {
  auto it = last_.find(source);
  if (it == last_.end()) {
    if (last_.size() >= max_) {
      auto oldest = std::min_element(last_.begin(), last_.end(),
                                     [](const auto& a, const auto& b) { return a.second.used < b.second.used; });
      last_.erase(oldest);
    }
    it = last_.emplace(source, Last{}).first;
  }
  it->second = Last{epoch, seq, ++uses_};
}

AuthResult CommandVerifier::verify(const signed_command_t& env, const std::string& channel, int64_t now_us,
                                   std::string* why) {
  auto no = [why](AuthResult r, const std::string& text) {
    if (why) *why = text;
    return r;
  };
  if (!text_terminated(env.source) || !text_terminated(env.channel))
    return no(AuthResult::kMalformed, "source or channel without its terminating NUL");
  if (field_text(env.channel) != channel)
    return no(AuthResult::kMalformed, "it carries channel '" + field_text(env.channel) + "', not " + channel);
  if (env.length < 0 || env.length > kMaxSignedPayload || static_cast<std::size_t>(env.length) != env.payload.size())
    return no(AuthResult::kMalformed,
              "payload length " + std::to_string(env.length) + " (0.." + std::to_string(kMaxSignedPayload) + ")");
  if (env.seq < 1 || env.epoch <= 0)
    return no(AuthResult::kMalformed,
              "epoch " + std::to_string(env.epoch) + " / seq " + std::to_string(env.seq) + " (both must be >= 1)");
  if (!digests_equal(reinterpret_cast<const uint8_t*>(env.key_id), key_.id.data(), key_.id.size()))
    return no(AuthResult::kUnknownKey, "signed under another key (key id not this set's)");
  const Digest t = command_tag(key_, env);
  if (!digests_equal(t.data(), env.tag, t.size())) return no(AuthResult::kBadTag, "the tag does not verify");
  if (env.utime < now_us - max_age_us_ || env.utime > now_us + max_age_us_)
    return no(AuthResult::kOld, "signed " + std::to_string((now_us - env.utime) / 1000) + " ms from now (at most " +
                                    std::to_string(max_age_us_ / 1000) + " ms either way)");
  const std::string source = field_text(env.source);
  if (!window_.fresh(source, env.epoch, env.seq))
    return no(AuthResult::kReplay,
              "epoch " + std::to_string(env.epoch) + " seq " + std::to_string(env.seq) + " is not newer than the last");
  window_.take(source, env.epoch, env.seq);
  return AuthResult::kOk;
}

CommandGate::CommandGate(std::shared_ptr<const CommandKey> key, MessageCounters& counters, Event event, Clock wall)
    : counters_(counters), event_(std::move(event)), wall_(std::move(wall)), verifier_(*key) {
  last_event_us_.fill(INT64_MIN);
}

void CommandGate::refuse_unsigned(const std::string& channel, const std::string& source) {
  refuse(AuthResult::kUnsigned, channel, source,
         "only signed commands are taken (on " + signed_channel(channel) + ": started with --command-key)");
}

void CommandGate::refuse(AuthResult r, const std::string& channel, const std::string& source, const std::string& why) {
  const auto i = static_cast<std::size_t>(r);
  ++refused_[i];
  counters_.reject(rejection_reason(r));
  const int64_t now = wall_();
  // at most one EVENT per reason per second (a flood of refused commands cannot flood the log)
  if (last_event_us_[i] != INT64_MIN && now - last_event_us_[i] < 1000000 && now >= last_event_us_[i]) {
    ++suppressed_[i];
    return;
  }
  last_event_us_[i] = now;
  // the count first: EVENT text is 200 bytes
  std::string text = channel + " from '" + source + "' refused (" + to_string(r) + ")";
  if (suppressed_[i] > 0) text += " [" + std::to_string(suppressed_[i]) + " more since the last such EVENT]";
  text += ": " + why;
  suppressed_[i] = 0;
  ++events_;
  if (event_) event_(text);
}

}  // namespace asv
