// Messaging shared by every node: wall clock, fixed-size text fields, and subscriptions that
// decode by hand so that a malformed message (random bytes, truncation, wrong fingerprint,
// hostile lengths) is counted and dropped instead of reaching a handler or throwing through C.
// The nodes publish and subscribe on a Transport (transport.hpp): LCM, or asv_sim's in-process
// dispatcher.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "asv/transport.hpp"

namespace asv {

// Wall clock in microseconds since the Unix epoch (the `utime` of every message).
int64_t wall_clock_us();

template <std::size_t N>
void set_text(int8_t (&dst)[N], std::string_view s) {
  std::memset(dst, 0, N);
  std::memcpy(dst, s.data(), s.size() < N - 1 ? s.size() : N - 1);
}

template <std::size_t N>
std::string get_text(const int8_t (&src)[N]) {
  std::size_t n = 0;
  while (n < N && src[n] != 0) ++n;
  return std::string(reinterpret_cast<const char*>(src), n);
}

struct MessageCounters {
  int64_t received = 0;   // messages on subscribed channels
  int64_t malformed = 0;  // could not be decoded: dropped
  int64_t rejected = 0;   // decoded but refused by the node (non-finite, out of order, ...)
  // `rejected` per reason (input_rejections_t.REASON_*; docs/security.md); reject() counts both
  int64_t reason[16] = {};
  void reject(int r) {
    ++rejected;
    ++reason[r >= 0 && r < 16 ? r : 0];
  }
};

// A message decoded by its LCM decoder, strictly: the whole buffer and nothing more, no exception
// (a hostile string length in a foreign type) escaping.
template <class Msg>
bool strict_decode(const lcm::ReceiveBuffer* rb, Msg& msg) {
  try {
    return rb->data_size <= static_cast<uint32_t>(INT32_MAX) &&
           msg.decode(rb->data, 0, static_cast<int>(rb->data_size)) == static_cast<int>(rb->data_size);
  } catch (...) {
    return false;
  }
}

// Subscriptions of one node on one transport (transport.hpp). Unsubscribes on destruction.
class Subscriptions {
 public:
  Subscriptions(TransportRef transport, MessageCounters& counters)
      : transport_(std::move(transport)), counters_(counters) {}
  ~Subscriptions();
  Subscriptions(const Subscriptions&) = delete;
  Subscriptions& operator=(const Subscriptions&) = delete;

  // `channel` is a regular expression as in lcm::LCM::subscribe. A message that does not decode
  // is counted as malformed and dropped. In process the decoded value may be shared with the
  // other subscriptions of the message (read-only).
  template <class Msg>
  void on(const std::string& channel, std::function<void(const Msg&, const std::string&)> handler) {
    add(channel,
        [this, handler = std::move(handler)](const lcm::ReceiveBuffer* rb, const std::string& ch, DecodeCache* cache) {
          if (cache) {
            const Msg* m = cache->get<Msg>([rb](Msg& out) { return strict_decode(rb, out); });
            if (!m) {
              ++counters_.malformed;
              return;
            }
            handler(*m, ch);
            return;
          }
          Msg msg;
          if (!strict_decode(rb, msg)) {
            ++counters_.malformed;
            return;
          }
          handler(msg, ch);
        });
  }
  // Raw bytes (e.g. for a logger); counted as received.
  void on_raw(const std::string& channel, std::function<void(const lcm::ReceiveBuffer*, const std::string&)> handler) {
    add(channel, [handler = std::move(handler)](const lcm::ReceiveBuffer* rb, const std::string& ch, DecodeCache*) {
      handler(rb, ch);
    });
  }

 private:
  void add(const std::string& channel, Transport::Handler fn);

  TransportRef transport_;
  MessageCounters& counters_;
  std::vector<Transport::SubscriptionId> ids_;
};

// Publish a message (encoded by its LCM encoder); returns false (and counts nothing) when the
// transport refuses it.
template <class Msg>
bool publish(Transport& transport, const std::string& channel, const Msg& msg) {
  const int size = msg.getEncodedSize();
  if (size < 0) return false;
  return transport.publish_encoded(
      channel, static_cast<uint32_t>(size),
      [](const void* m, uint8_t* buf, uint32_t n) {
        return static_cast<const Msg*>(m)->encode(buf, 0, static_cast<int>(n)) == static_cast<int>(n);
      },
      &msg);
}
template <class Msg>
bool publish(lcm::LCM& lcm, const std::string& channel, const Msg& msg) {
  return lcm.publish(channel, &msg) == 0;
}

std::string leg_state_channel(int leg);  // "LEG_STATE_<leg>"

}  // namespace asv
