// What every executable of the process set shares (docs/processes.md): the default LCM URL, a
// stderr log with the process's name, SIGINT/SIGTERM handling, HEARTBEAT at 10 Hz, and a loop that
// handles LCM messages with microsecond timeouts between the node's timers.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "asv/heartbeat_t.hpp"
#include "asv/lcm_glue.hpp"

namespace asv {

constexpr const char* kDefaultLcmUrl = "udpm://239.255.76.67:7667?ttl=0";

int64_t monotonic_us();

// Log one line to stderr as "[name] text".
void log_line(const std::string& name, const std::string& text);

// SIGINT and SIGTERM set a flag (the node finishes its current tick, then the process exits 0).
void install_stop_signals();
bool stop_requested();

class HeartbeatPublisher {
 public:
  HeartbeatPublisher(lcm::LCM& lcm, std::string name, const MessageCounters* counters);
  void set_state(int8_t s) { state_ = s; }
  void set_tick(int64_t t) { tick_ = t; }
  void poll(int64_t mono_now_us);  // publishes when 100 ms have passed (and the first time)
  void publish_now();

 private:
  lcm::LCM& lcm_;
  std::string name_;
  const MessageCounters* counters_;
  int8_t state_ = heartbeat_t::STATE_RUNNING;
  int64_t tick_ = 0, seq_ = 0, last_us_ = -1, rejections_seq_ = 0;
};

// Handles LCM messages until done() or a stop signal. Calls poll(now) after every message and at
// least every 10 ms, and wakes up for wakeup() (monotonic us; <= 0: no timer). `fds`: more
// descriptors to wait on next to LCM's (a leg bus's sockets): when one is readable, poll(now) runs
// (it reads them). Returns false on an LCM error.
bool run_loop(lcm::LCM& lcm, const std::function<void(int64_t)>& poll, const std::function<int64_t()>& wakeup,
              const std::function<bool()>& done, const std::vector<int>& fds = {});

// The loop of a node process that only reacts to messages: HEARTBEAT at 10 Hz with the node's
// counters and last tick, until SIGINT/SIGTERM; then a last STOPPING heartbeat. Returns false on an
// LCM error.
// Optional timers of such a node: poll(now) after every message and at least every 10 ms,
// wakeup() the next time it needs (monotonic us; <= 0: none), state() the heartbeat state;
// fds: more descriptors to wake up for (run_loop); ready(): while it returns false no HEARTBEAT is
// published yet (a node that is not ready to take part, e.g. a leg controller that has not heard
// its actuator node on the leg bus; docs/legbus.md "In the process set").
struct ServeHooks {
  std::function<void(int64_t)> poll;
  std::function<int64_t()> wakeup;
  std::function<int8_t()> state;
  std::vector<int> fds;
  std::function<bool()> ready;
};
bool serve(lcm::LCM& lcm, const std::string& name, const MessageCounters& counters,
           const std::function<int64_t()>& last_tick, const ServeHooks& hooks = {});

}  // namespace asv
