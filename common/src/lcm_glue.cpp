#include "asv/lcm_glue.hpp"

#include <chrono>

namespace asv {

int64_t wall_clock_us() {
  using namespace std::chrono;
  return duration_cast<microseconds>(system_clock::now().time_since_epoch()).count();
}

Subscriptions::~Subscriptions() {
  for (Transport::SubscriptionId id : ids_) transport_.get().unsubscribe(id);
}

void Subscriptions::add(const std::string& channel, Transport::Handler fn) {
  MessageCounters* counters = &counters_;
  ids_.push_back(transport_.get().subscribe(
      channel, [counters, fn = std::move(fn)](const lcm::ReceiveBuffer* rb, const std::string& ch, DecodeCache* cache) {
        ++counters->received;
        fn(rb, ch, cache);
      }));
}

std::string leg_state_channel(int leg) { return "LEG_STATE_" + std::to_string(leg); }

}  // namespace asv
