// LCM plumbing shared by every node: wall clock, fixed-size text fields, and subscriptions that
// decode by hand so that a malformed message (random bytes, truncation, wrong fingerprint,
// hostile lengths) is counted and dropped instead of reaching a handler or throwing through C.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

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
};

// Subscriptions of one node on one LCM handle. Unsubscribes on destruction.
class Subscriptions {
 public:
  Subscriptions(lcm::LCM& lcm, MessageCounters& counters) : lcm_(lcm), counters_(counters) {}
  ~Subscriptions();
  Subscriptions(const Subscriptions&) = delete;
  Subscriptions& operator=(const Subscriptions&) = delete;

  // `channel` is a regular expression as in lcm::LCM::subscribe.
  template <class Msg>
  void on(const std::string& channel, std::function<void(const Msg&, const std::string&)> handler) {
    add(channel, [this, handler = std::move(handler)](const lcm::ReceiveBuffer* rb, const std::string& ch) {
      Msg msg;
      bool ok = false;
      try {
        ok = rb->data_size <= static_cast<uint32_t>(INT32_MAX) &&
             msg.decode(rb->data, 0, static_cast<int>(rb->data_size)) == static_cast<int>(rb->data_size);
      } catch (...) {
        ok = false;  // e.g. a hostile string length in a foreign type
      }
      if (!ok) {
        ++counters_.malformed;
        return;
      }
      handler(msg, ch);
    });
  }
  // Raw bytes (e.g. for a logger); counted as received.
  void on_raw(const std::string& channel, std::function<void(const lcm::ReceiveBuffer*, const std::string&)> handler) {
    add(channel, std::move(handler));
  }

 private:
  static constexpr int kQueueCapacity = 1000;  // undispatched messages per subscription
  using Raw = std::function<void(const lcm::ReceiveBuffer*, const std::string&)>;
  struct Entry {
    Subscriptions* owner;
    Raw fn;
    lcm::Subscription* sub = nullptr;
  };
  static void trampoline(const lcm::ReceiveBuffer* rb, const std::string& ch, Entry* e);
  void add(const std::string& channel, Raw fn);

  lcm::LCM& lcm_;
  MessageCounters& counters_;
  std::vector<std::unique_ptr<Entry>> entries_;
};

// Publish a message; returns false (and counts nothing) when LCM refuses it.
template <class Msg>
bool publish(lcm::LCM& lcm, const std::string& channel, const Msg& msg) {
  return lcm.publish(channel, &msg) == 0;
}

std::string leg_state_channel(int leg);  // "LEG_STATE_<leg>"

}  // namespace asv
