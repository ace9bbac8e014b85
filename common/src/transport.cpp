#include "asv/transport.hpp"

#include <algorithm>
#include <cstring>

namespace asv {

// ---------------------------------------------------------------------------------- DecodeCache

DecodeCache::~DecodeCache() {
  for (Slot& s : slots_) s.destroy(s.obj);
}

DecodeCache::Slot& DecodeCache::slot(const void* t, void* (*create)(), void (*destroy)(void*)) {
  for (Slot& s : slots_)
    if (s.tag == t) return s;
  slots_.push_back(Slot{t, create(), destroy, 0, false});
  return slots_.back();
}

// ------------------------------------------------------------------------------------ Transport

bool Transport::publish_encoded(const std::string& channel, uint32_t size, Encoder encode, const void* msg) {
  thread_local std::vector<uint8_t> scratch;
  scratch.resize(size);
  return encode(msg, scratch.data(), size) && publish(channel, scratch.data(), size);
}

int Transport::dispatch_all() {
  int n = 0, r;
  while ((r = dispatch_one()) > 0) ++n;
  return r < 0 ? -1 : n;
}

// --------------------------------------------------------------------------------- LcmTransport

LcmTransport::~LcmTransport() {
  for (auto& [id, e] : entries_)
    if (e->sub) lcm_.unsubscribe(e->sub);
}

bool LcmTransport::publish(const std::string& channel, const void* data, uint32_t size) {
  return lcm_.publish(channel, data, size) == 0;
}

void LcmTransport::trampoline(const lcm::ReceiveBuffer* rb, const std::string& channel, Entry* e) {
  e->fn(rb, channel, nullptr);
}

Transport::SubscriptionId LcmTransport::subscribe(const std::string& channel, Handler handler) {
  auto e = std::make_unique<Entry>(Entry{std::move(handler), nullptr});
  e->sub = lcm_.subscribeFunction(channel, &LcmTransport::trampoline, e.get());
  if (e->sub) e->sub->setQueueCapacity(kQueueCapacity);
  const SubscriptionId id = next_id_++;
  entries_.emplace(id, std::move(e));
  return id;
}

void LcmTransport::unsubscribe(SubscriptionId id) {
  auto it = entries_.find(id);
  if (it == entries_.end()) return;
  if (it->second->sub) lcm_.unsubscribe(it->second->sub);
  entries_.erase(it);
}

int LcmTransport::dispatch_one() { return lcm_.handleTimeout(0); }

TransportRef::TransportRef(lcm::LCM& lcm) : own_(std::make_shared<LcmTransport>(lcm)), t_(own_.get()) {}

// ------------------------------------------------------------------------------ InprocTransport

InprocTransport::~InprocTransport() = default;

InprocTransport::Channel& InprocTransport::channel(const std::string& name) {
  auto it = channels_.find(name);
  if (it == channels_.end()) {
    auto c = std::make_unique<Channel>();
    c->name = name;
    it = channels_.emplace(name, std::move(c)).first;
  }
  return *it->second;
}

const std::vector<InprocTransport::Sub*>& InprocTransport::matching(Channel& c) {
  if (c.generation != generation_) {
    c.subs.clear();
    for (const auto& s : subs_)
      if (s->active && std::regex_match(c.name, s->re)) c.subs.push_back(s.get());
    c.generation = generation_;
  }
  return c.subs;
}

InprocTransport::Item& InprocTransport::push() {
  if (tail_ == queue_.size()) queue_.emplace_back();
  Item& it = queue_[tail_++];
  it.channel = nullptr;
  it.task = nullptr;
  return it;
}

bool InprocTransport::publish(const std::string& name, const void* data, uint32_t size) {
  Channel& c = channel(name);
  ++c.stats.messages;
  c.stats.bytes += size;
  if (matching(c).empty()) return true;  // nobody listens: dropped, as memq:// does
  Item& it = push();
  it.channel = &c;
  it.bytes.assign(static_cast<const uint8_t*>(data), static_cast<const uint8_t*>(data) + size);
  return true;
}

bool InprocTransport::publish_encoded(const std::string& name, uint32_t size, Encoder encode, const void* msg) {
  Channel& c = channel(name);
  if (matching(c).empty()) {  // dropped (memq:// too), but encoded all the same
    thread_local std::vector<uint8_t> scratch;
    scratch.resize(size);
    if (!encode(msg, scratch.data(), size)) return false;
  } else {
    Item& it = push();
    it.bytes.resize(size);
    if (!encode(msg, it.bytes.data(), size)) {
      --tail_;
      return false;
    }
    it.channel = &c;
  }
  ++c.stats.messages;
  c.stats.bytes += size;
  return true;
}

void InprocTransport::post(std::function<void()> task) {
  Item& it = push();
  it.task = std::move(task);
}

Transport::SubscriptionId InprocTransport::subscribe(const std::string& channel, Handler handler) {
  // LCM matches the whole name: "^channel$"
  auto s = std::make_unique<Sub>(Sub{next_id_++, std::regex(channel), std::move(handler)});
  const SubscriptionId id = s->id;
  subs_.push_back(std::move(s));
  ++generation_;
  return id;
}

void InprocTransport::unsubscribe(SubscriptionId id) {
  for (auto& s : subs_)
    if (s->id == id && s->active) {
      s->active = false;
      ++generation_;
      dead_ = true;
    }
  if (dispatching_ == 0) collect();
}

void InprocTransport::collect() {
  if (!dead_) return;
  subs_.erase(std::remove_if(subs_.begin(), subs_.end(), [](const auto& s) { return !s->active; }), subs_.end());
  dead_ = false;
}

int InprocTransport::dispatch_one() {
  if (head_ == tail_) return 0;
  // The item stays in place while its handlers run (they may publish: the vector may grow, so
  // it is referred to by index); no slot is reused while a message is being dispatched.
  const std::size_t at = head_++;
  ++dispatching_;
  if (Channel* c = queue_[at].channel) {
    // the subscriptions when the message is taken; those removed meanwhile are skipped
    const std::vector<Sub*>& m = matching(*c);
    Sub* small[16];
    std::vector<Sub*> large;
    Sub** subs = small;
    const std::size_t n = m.size();
    if (n > 16) {
      large = m;
      subs = large.data();
    } else {
      std::copy(m.begin(), m.end(), small);
    }
    std::vector<uint8_t> bytes = std::move(queue_[at].bytes);  // stable while the queue grows
    lcm::ReceiveBuffer rb{bytes.data(), static_cast<uint32_t>(bytes.size()), 0};
    cache_.next_message();
    for (std::size_t i = 0; i < n; ++i)
      if (subs[i]->active) subs[i]->fn(&rb, c->name, &cache_);
    queue_[at].bytes = std::move(bytes);  // back, for reuse
  } else {
    std::function<void()> task = std::move(queue_[at].task);
    task();
  }
  if (--dispatching_ == 0) {
    collect();
    if (head_ == tail_) {
      head_ = tail_ = 0;  // empty: start again at the front
    } else if (head_ >= 1024 && 2 * head_ >= tail_) {
      // never empty for long: the delivered items (and their buffers) go to the back
      std::rotate(queue_.begin(), queue_.begin() + static_cast<std::ptrdiff_t>(head_),
                  queue_.begin() + static_cast<std::ptrdiff_t>(tail_));
      tail_ -= head_;
      head_ = 0;
    }
  }
  return 1;
}

std::map<std::string, InprocTransport::ChannelStats> InprocTransport::stats() const {
  std::map<std::string, ChannelStats> out;
  for (const auto& [name, c] : channels_)
    if (c->stats.messages > 0) out[name] = c->stats;
  return out;
}

}  // namespace asv
