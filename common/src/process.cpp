#include "asv/process.hpp"

#include "asv/input_rejections_t.hpp"

#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>

namespace asv {

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_stop(int) { g_stop = 1; }
}  // namespace

int64_t monotonic_us() {
  using namespace std::chrono;
  return duration_cast<microseconds>(steady_clock::now().time_since_epoch()).count();
}

void log_line(const std::string& name, const std::string& text) {
  std::fprintf(stderr, "[%s] %s\n", name.c_str(), text.c_str());
  std::fflush(stderr);
}

void install_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_stop;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocking poll returns EINTR at once
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool stop_requested() { return g_stop != 0; }

HeartbeatPublisher::HeartbeatPublisher(lcm::LCM& lcm, std::string name, const MessageCounters* counters)
    : lcm_(lcm), name_(std::move(name)), counters_(counters) {}

void HeartbeatPublisher::publish_now() {
  heartbeat_t h{};
  h.utime = wall_clock_us();
  set_text(h.name, name_);
  h.pid = static_cast<int32_t>(::getpid());
  h.seq = ++seq_;
  h.state = state_;
  h.tick = tick_;
  if (counters_) {
    h.received = counters_->received;
    h.malformed = counters_->malformed;
    h.rejected = counters_->rejected;
  }
  publish(lcm_, "HEARTBEAT", h);
  // the refusals per reason (docs/security.md): 1 Hz, and with the last heartbeat
  if (counters_ && (seq_ % 10 == 1 || state_ == heartbeat_t::STATE_STOPPING)) {
    input_rejections_t r{};
    r.utime = h.utime;
    set_text(r.name, name_);
    r.pid = h.pid;
    r.seq = ++rejections_seq_;
    r.received = counters_->received;
    r.malformed = counters_->malformed;
    for (int i = 0; i < 16; ++i) r.count[i] = counters_->reason[i];
    publish(lcm_, "INPUT_REJECTIONS", r);
  }
}

void HeartbeatPublisher::poll(int64_t now) {
  if (last_us_ < 0 || now - last_us_ >= 100000) {
    last_us_ = last_us_ < 0 ? now : last_us_ + 100000 * ((now - last_us_) / 100000);
    publish_now();
  }
}

bool run_loop(lcm::LCM& lcm, const std::function<void(int64_t)>& poll, const std::function<int64_t()>& wakeup,
              const std::function<bool()>& done, const std::vector<int>& fds) {
  std::vector<pollfd> p(1 + fds.size());
  p[0] = pollfd{lcm.getFileno(), POLLIN, 0};
  for (std::size_t i = 0; i < fds.size(); ++i) p[1 + i] = pollfd{fds[i], POLLIN, 0};
  while (!stop_requested() && !done()) {
    const int64_t now = monotonic_us();
    int64_t wait = 10000;
    const int64_t w = wakeup();
    if (w > 0) wait = std::clamp<int64_t>(w - now, 0, wait);
    for (auto& q : p) q.revents = 0;
    timespec ts{static_cast<time_t>(wait / 1000000), static_cast<long>((wait % 1000000) * 1000)};
    const int r = ::ppoll(p.data(), p.size(), &ts, nullptr);
    if (r < 0 && errno != EINTR) return false;
    if (r > 0 && (p[0].revents & POLLIN)) {
      if (lcm.handle() != 0) return false;
      // everything else that is already here, before the timers look at what has arrived (a
      // process that was descheduled must not take its own backlog for missing messages)
      for (int n = 0; n < 10000; ++n) {
        const int h = lcm.handleTimeout(0);
        if (h < 0) return false;
        if (h == 0) break;
      }
    }
    poll(monotonic_us());
  }
  return true;
}

bool serve(lcm::LCM& lcm, const std::string& name, const MessageCounters& counters,
           const std::function<int64_t()>& last_tick, const ServeHooks& hooks) {
  HeartbeatPublisher hb(lcm, name, &counters);
  const bool ok = run_loop(
      lcm,
      [&](int64_t now) {
        if (hooks.poll) hooks.poll(now);
        hb.set_tick(last_tick());
        if (hooks.state) hb.set_state(hooks.state());
        if (!hooks.ready || hooks.ready()) hb.poll(now);
      },
      [&] { return hooks.wakeup ? hooks.wakeup() : int64_t{0}; }, [] { return false; }, hooks.fds);
  hb.set_state(heartbeat_t::STATE_STOPPING);
  hb.publish_now();
  return ok;
}

}  // namespace asv
