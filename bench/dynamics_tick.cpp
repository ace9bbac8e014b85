// The dynamics model's cost per tick (docs/benchmarks.md "The dynamics model"): DynamicsModel::step (accelerations,
// the inverse dynamics of the 24-dof tree, the ZMP, the foot forces by the stated rule with the feasibility check,
// the actuator loads and power) over the ticks of a wave walk that starts, turns and stops and of an FTL walk,
// recorded first from the core's walking loop. This thread's CPU time, so that a loaded machine does not count.
// usage: asv_bench_dynamics_tick [REPEATS]   (default 20: 20 x 2,400 ticks)
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "asv/dynamics.hpp"
#include "asv/walk_cycle.hpp"

namespace {

double cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

std::vector<asv::DynamicsInput> record(asv::Gait gait, int ticks) {
  using namespace asv;
  WalkConfig cfg;
  WalkSupervisor sup(cfg, gait);
  std::vector<LegController> legs;
  for (int leg = 1; leg <= kNumLegs; ++leg) legs.emplace_back(leg);
  std::vector<DynamicsInput> out;
  for (int k = 1; k <= ticks; ++k) {
    DriverInput in;
    in.kind = DriverInput::Kind::Motion;
    in.gait = gait;
    const double t = k * cfg.dt;
    if (gait == Gait::Wave)
      in.vx = t < 9.0 ? 0.5 : 0.0, in.vy = t > 4.0 && t < 9.0 ? 0.1 : 0.0, in.wz = t > 4.0 && t < 9.0 ? 0.1 : 0.0;
    else
      in.speed = 0.5, in.heading = t > 6.0 ? 0.2 : 0.0;
    const SupervisorTick tk = sup.step(in);
    DynamicsInput d;
    d.dt = cfg.dt;
    d.pose = tk.pose;
    d.rates = tk.rates;
    for (int leg = 1; leg <= kNumLegs; ++leg) {
      const LegTickResult r = legs[leg - 1].step(leg_tick_command(tk, sup, leg));
      sup.update_leg(leg, r.state, tk.tick);
      d.foot_earth[leg - 1] = r.state.foot_earth;
      d.support[leg - 1] = r.state.sub == SubPhase::Support;
    }
    out.push_back(d);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::atoi(argv[1]) : 20;
  if (repeats <= 0) {
    std::fprintf(stderr, "usage: asv_bench_dynamics_tick [REPEATS > 0]\n");
    return 2;
  }
  std::vector<asv::DynamicsInput> ticks = record(asv::Gait::Wave, 1200);
  const std::vector<asv::DynamicsInput> ftl = record(asv::Gait::Ftl, 1200);
  ticks.insert(ticks.end(), ftl.begin(), ftl.end());
  std::vector<double> per_tick;
  double sink = 0.0;
  for (int r = 0; r < repeats; ++r) {
    asv::DynamicsModel model;
    const double t0 = cpu_s();
    for (std::size_t k = 0; k < ticks.size(); ++k) {
      asv::DynamicsInput in = ticks[k];
      in.reset = k == 0 || k == 1200;
      sink += model.step(in).ground.zmp_margin;
    }
    per_tick.push_back((cpu_s() - t0) / static_cast<double>(ticks.size()));
  }
  std::sort(per_tick.begin(), per_tick.end());
  std::printf("dynamics model: %zu ticks x %d: median %.2f us per tick (min %.2f, max %.2f; checksum %.6g)\n",
              ticks.size(), repeats, 1e6 * per_tick[per_tick.size() / 2], 1e6 * per_tick.front(), 1e6 * per_tick.back(),
              sink);
  return 0;
}
