// What the walking laws cost per tick (docs/benchmarks.md "The walking laws"): WalkSupervisor::step with
// each combination of period_law (listing, stability) and steering_law (centroid, minmax; FTL only) over the
// same commanded walk (wave: straight, then sideways and turning, then a stop; FTL: straight, then a turn),
// the six legs stepped as in asv_sim but not timed. This thread's CPU time, so that a loaded machine does not
// count; the median of REPEATS runs.
// usage: asv_bench_laws_tick [REPEATS]   (default 5: 5 x 1,500 ticks per combination)
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "asv/walk_cycle.hpp"

namespace {

using namespace asv;

double cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

constexpr int kTicks = 1500;

// CPU seconds per tick of the supervisor's step alone, and the walk's distance (a check that it walked)
struct Run {
  double per_tick = 0;
  double distance = 0;
};

Run run(Gait gait, PeriodLaw period, SteeringLaw steering) {
  WalkConfig cfg;
  cfg.period_law = period;
  cfg.steering_law = steering;
  WalkSupervisor sup(cfg, gait);
  std::vector<LegController> legs;
  for (int leg = 1; leg <= kNumLegs; ++leg) legs.emplace_back(leg);
  double spent = 0;
  Run r;
  Vec3 last = Vec3::Zero();
  for (int k = 1; k <= kTicks; ++k) {
    DriverInput in;
    in.kind = DriverInput::Kind::Motion;
    in.gait = gait;
    const double t = k * cfg.dt;
    if (gait == Gait::Wave)
      in.vx = t < 12.0 ? 0.5 : 0.0, in.vy = t > 5.0 && t < 12.0 ? 0.1 : 0.0, in.wz = t > 5.0 && t < 12.0 ? 0.1 : 0.0;
    else
      in.speed = 0.5, in.heading = t > 6.0 ? 0.05 : 0.0;
    const double t0 = cpu_s();
    const SupervisorTick tk = sup.step(in);
    spent += cpu_s() - t0;
    for (int leg = 1; leg <= kNumLegs; ++leg) {
      const LegTickResult res = legs[leg - 1].step(leg_tick_command(tk, sup, leg));
      sup.update_leg(leg, res.state, tk.tick);
    }
    const Vec3 p = tk.pose.position;
    if (k > 1) r.distance += (p - last).norm();
    last = p;
  }
  r.per_tick = spent / kTicks;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::atoi(argv[1]) : 5;
  if (repeats <= 0) {
    std::fprintf(stderr, "usage: asv_bench_laws_tick [REPEATS > 0]\n");
    return 2;
  }
  struct Combo {
    const char* name;
    Gait gait;
    PeriodLaw period;
    SteeringLaw steering;
  };
  const Combo combos[] = {
      {"wave  period listing   (steering: none)", Gait::Wave, PeriodLaw::Listing, SteeringLaw::Centroid},
      {"wave  period stability (steering: none)", Gait::Wave, PeriodLaw::Stability, SteeringLaw::Centroid},
      {"ftl   period listing   steering centroid", Gait::Ftl, PeriodLaw::Listing, SteeringLaw::Centroid},
      {"ftl   period listing   steering minmax  ", Gait::Ftl, PeriodLaw::Listing, SteeringLaw::Minmax},
      {"ftl   period stability steering centroid", Gait::Ftl, PeriodLaw::Stability, SteeringLaw::Centroid},
      {"ftl   period stability steering minmax  ", Gait::Ftl, PeriodLaw::Stability, SteeringLaw::Minmax},
  };
  std::printf("the supervisor's step per tick, %d ticks x %d runs (median; this thread's CPU time)\n", kTicks, repeats);
  for (const Combo& c : combos) {
    std::vector<double> t;
    double distance = 0;
    for (int i = 0; i < repeats; ++i) {
      const Run r = run(c.gait, c.period, c.steering);
      t.push_back(r.per_tick);
      distance = r.distance;
    }
    std::sort(t.begin(), t.end());
    std::printf("  %s: %8.2f us per tick (min %.2f, max %.2f); walked %.2f m\n", c.name, 1e6 * t[t.size() / 2],
                1e6 * t.front(), 1e6 * t.back(), distance);
  }
  return 0;
}
