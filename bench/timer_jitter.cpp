// The platform's timer floor: how often a process that does nothing but sleep to absolute
// deadlines wakes more than one period late. No LCM, no walking logic: if this misses deadlines,
// no realtime set on the same machine can meet them. Run plain and under `chrt -f 10`.
// usage: asv_bench_timer_jitter PERIOD_US COUNT
#include <time.h>

#include <cstdio>
#include <cstdlib>

namespace {
long long now_ns() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec * 1000000000LL + t.tv_nsec;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 || std::atol(argv[1]) <= 0 || std::atoi(argv[2]) <= 0) {
    std::fprintf(stderr, "usage: asv_bench_timer_jitter PERIOD_US COUNT\n");
    return 2;
  }
  const long long period = std::atol(argv[1]) * 1000LL;
  const int n = std::atoi(argv[2]);
  long long next = now_ns() + period, worst = 0;
  int late = 0;
  for (int i = 0; i < n; ++i) {
    const timespec ts{static_cast<time_t>(next / 1000000000LL), static_cast<long>(next % 1000000000LL)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    const long long d = now_ns() - next;
    if (d > worst) worst = d;
    if (d > period) ++late;
    next += period;
  }
  std::printf("{\"period_us\": %lld, \"wakeups\": %d, \"late\": %d, \"late_share\": %.4f, \"worst_ms\": %.2f}\n",
              period / 1000, n, late, static_cast<double>(late) / n, worst / 1e6);
  return 0;
}
