// The transport the nodes talk over (docs/architecture.md "Transports"): publish encoded bytes on
// a channel, subscribe to channels (regular expressions, as LCM's), dispatch what has arrived.
// Two implementations:
//   - LcmTransport: an lcm::LCM handle (udpm:// for the process set, memq:// for tests);
//   - InprocTransport: a synchronous in-process dispatcher for asv_sim, with memq://'s delivery
//     order (one FIFO of every published message; each message goes to the subscriptions of its
//     channel in the order they were made) without its notification pipe and lock.
// Nodes never see which one they run on; they use Subscriptions and publish() (lcm_glue.hpp),
// which encode and decode every message with the same strict LCM decoders on both.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <regex>
#include <string>
#include <unordered_map>
#include <vector>

namespace asv {

// Decoded values of the message being dispatched, shared read-only by the subscriptions of one
// process: each type is decoded at most once per message (InprocTransport only).
class DecodeCache {
 public:
  DecodeCache() = default;
  DecodeCache(const DecodeCache&) = delete;
  DecodeCache& operator=(const DecodeCache&) = delete;
  ~DecodeCache();
  // The message as `Msg`: decoded by `decode(out)` on first use for this message, nullptr when
  // that failed (malformed).
  template <class Msg, class Decode>
  const Msg* get(Decode&& decode) {
    Slot& s = slot(
        &tag<Msg>, [] { return static_cast<void*>(new Msg()); }, [](void* p) { delete static_cast<Msg*>(p); });
    if (s.serial != serial_) {
      s.serial = serial_;
      s.ok = decode(*static_cast<Msg*>(s.obj));
    }
    return s.ok ? static_cast<const Msg*>(s.obj) : nullptr;
  }
  void next_message() { ++serial_; }

 private:
  template <class Msg>
  static inline const char tag = 0;  // one address per message type
  struct Slot {
    const void* tag;
    void* obj;
    void (*destroy)(void*);
    uint64_t serial;
    bool ok;
  };
  Slot& slot(const void* t, void* (*create)(), void (*destroy)(void*));
  std::vector<Slot> slots_;
  uint64_t serial_ = 1;
};

class Transport {
 public:
  // One delivery: the encoded bytes (rb->data, rb->data_size) on `channel`; `cache` is non-null
  // when the transport shares decoded values between the subscriptions of a message.
  using Handler = std::function<void(const lcm::ReceiveBuffer* rb, const std::string& channel, DecodeCache* cache)>;
  using SubscriptionId = uint64_t;

  virtual ~Transport() = default;
  // Returns false when the transport refuses the message.
  virtual bool publish(const std::string& channel, const void* data, uint32_t size) = 0;
  // The same, with the bytes written by `encode(buffer)` (exactly `size` of them; false: refused)
  // straight into the transport's buffer. The default encodes into a scratch buffer.
  using Encoder = bool (*)(const void* msg, uint8_t* buffer, uint32_t size);
  virtual bool publish_encoded(const std::string& channel, uint32_t size, Encoder encode, const void* msg);
  // `channel`: a regular expression matched against the whole channel name.
  virtual SubscriptionId subscribe(const std::string& channel, Handler handler) = 0;
  virtual void unsubscribe(SubscriptionId id) = 0;
  // Delivers one waiting message to its subscriptions without blocking: 1 if one was delivered,
  // 0 if none was waiting, -1 on an error.
  virtual int dispatch_one() = 0;
  // Delivers until nothing is waiting (including what the handlers publish meanwhile): the number
  // delivered, or -1 on an error.
  int dispatch_all();
};

// Over an lcm::LCM handle (not owned). Every subscription decodes for itself, as before.
class LcmTransport final : public Transport {
 public:
  explicit LcmTransport(lcm::LCM& lcm) : lcm_(lcm) {}
  ~LcmTransport() override;
  bool publish(const std::string& channel, const void* data, uint32_t size) override;
  SubscriptionId subscribe(const std::string& channel, Handler handler) override;
  void unsubscribe(SubscriptionId id) override;
  int dispatch_one() override;
  lcm::LCM& lcm() { return lcm_; }

 private:
  // LCM drops, silently, what arrives while a subscription already has 30 undispatched messages
  // (its default): a burst of a few hundred (a flood, a fuzzer, a slow tick) must be counted, not
  // lost. Bounded: the messages wait in LCM's fixed receive ring.
  static constexpr int kQueueCapacity = 1000;
  struct Entry {
    Handler fn;
    lcm::Subscription* sub = nullptr;
  };
  static void trampoline(const lcm::ReceiveBuffer* rb, const std::string& channel, Entry* e);
  lcm::LCM& lcm_;
  std::map<SubscriptionId, std::unique_ptr<Entry>> entries_;
  SubscriptionId next_id_ = 1;
};

// What a node is given: a transport, or an lcm::LCM handle (then an LcmTransport over it, shared
// by the copies of this reference). Implicit both ways, so `Node node(lcm, ...)` keeps working.
class TransportRef {
 public:
  TransportRef(Transport& t) : t_(&t) {}  // NOLINT(google-explicit-constructor)
  TransportRef(lcm::LCM& lcm);            // NOLINT(google-explicit-constructor)
  Transport& get() const { return *t_; }
  operator Transport&() const { return *t_; }  // NOLINT(google-explicit-constructor)

 private:
  std::shared_ptr<Transport> own_;
  Transport* t_;
};

// The synchronous in-process dispatcher (asv_sim). Single-threaded: publish() appends the bytes
// to one FIFO, dispatch_one() takes the oldest message and calls the subscriptions matching its
// channel when it is taken, in the order they were made (those made or removed meanwhile by
// the handlers: not called), exactly as memq:// does. A message published on a channel nobody
// subscribes to is dropped at once (memq:// too). Channel names are opaque text: a later in-process
// bus (a CAN leg bus with one channel per frame identifier, say) posts onto the same FIFO, so the
// order of everything in the process stays one order. post() queues a plain task in that order.
class InprocTransport final : public Transport {
 public:
  InprocTransport() = default;
  ~InprocTransport() override;
  bool publish(const std::string& channel, const void* data, uint32_t size) override;
  bool publish_encoded(const std::string& channel, uint32_t size, Encoder encode, const void* msg) override;
  SubscriptionId subscribe(const std::string& channel, Handler handler) override;
  void unsubscribe(SubscriptionId id) override;
  int dispatch_one() override;
  // A task run by dispatch_one() in its place in the FIFO.
  void post(std::function<void()> task);
  bool idle() const { return head_ == queue_.size(); }

  // Messages and bytes published per channel since the start (dropped ones included).
  struct ChannelStats {
    int64_t messages = 0, bytes = 0;
  };
  std::map<std::string, ChannelStats> stats() const;

 private:
  struct Sub {
    SubscriptionId id;
    std::regex re;
    Handler fn;
    bool active = true;
  };
  struct Channel {
    std::string name;
    std::vector<Sub*> subs;   // matching active subscriptions, in subscription order
    uint64_t generation = 0;  // of subs_ when `subs` was computed
    ChannelStats stats;
  };
  struct Item {
    Channel* channel = nullptr;  // nullptr: a task
    std::vector<uint8_t> bytes;
    std::function<void()> task;
  };
  Channel& channel(const std::string& name);
  const std::vector<Sub*>& matching(Channel& c);
  void collect();
  Item& push();  // a new item at the tail (its byte buffer reused)

  std::unordered_map<std::string, std::unique_ptr<Channel>> channels_;
  std::vector<std::unique_ptr<Sub>> subs_;  // subscription order
  uint64_t generation_ = 1;
  SubscriptionId next_id_ = 1;
  // The FIFO: items [head_, tail_) wait; delivered ones keep their buffers for reuse; the
  // vector is rewound once it is empty (between dispatches).
  std::vector<Item> queue_;
  std::size_t head_ = 0, tail_ = 0;
  int dispatching_ = 0;
  bool dead_ = false;  // a subscription was removed while dispatching
  DecodeCache cache_;
};

}  // namespace asv
