#include "asv/lcm_glue.hpp"

#include <chrono>

namespace asv {

int64_t wall_clock_us() {
  using namespace std::chrono;
  return duration_cast<microseconds>(system_clock::now().time_since_epoch()).count();
}

Subscriptions::~Subscriptions() {
  for (auto& e : entries_)
    if (e->sub) lcm_.unsubscribe(e->sub);
}

void Subscriptions::trampoline(const lcm::ReceiveBuffer* rb, const std::string& ch, Entry* e) {
  ++e->owner->counters_.received;
  e->fn(rb, ch);
}

void Subscriptions::add(const std::string& channel, Raw fn) {
  auto e = std::make_unique<Entry>(Entry{this, std::move(fn), nullptr});
  e->sub = lcm_.subscribeFunction(channel, &Subscriptions::trampoline, e.get());
  // LCM drops, silently, what arrives while a subscription already has 30 undispatched messages
  // (its default): a burst of a few hundred (a flood, a fuzzer, a slow tick) must be counted, not
  // lost. Bounded: the messages wait in LCM's fixed receive ring.
  if (e->sub) e->sub->setQueueCapacity(kQueueCapacity);
  entries_.push_back(std::move(e));
}

std::string leg_state_channel(int leg) { return "LEG_STATE_" + std::to_string(leg); }

}  // namespace asv
