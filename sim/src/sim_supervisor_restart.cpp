#include "asv/sim_supervisor_restart.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "asv/event_t.hpp"

namespace asv {

int check_supervisor_kills(const Scenario& sc, bool leg_bus) {
  for (const ScenarioFault& f : sc.faults) {
    if (f.kind != ScenarioFault::Kind::KillSupervisor) continue;
    if (!sc.auto_restart) {
      std::fprintf(stderr,
                   "asv_sim: %s: faults[%d]: a kill of the supervisor needs \"auto_restart\": true in process (the "
                   "simulator restarts it after restart_backoff); without a restart run it with ./asv up\n",
                   sc.path.c_str(), f.index);
      return 2;
    }
    if (leg_bus) {
      std::fprintf(stderr,
                   "asv_sim: %s: faults[%d]: a kill of the supervisor is not simulated with the leg bus; run it "
                   "without --leg-bus or with ./asv up\n",
                   sc.path.c_str(), f.index);
      return 2;
    }
  }
  return 0;
}

bool SimSupervisorRestart::run(const ScenarioFault& f, int64_t k, const Event& event) {
  const int64_t dt_us = std::max<int64_t>(1, std::llround(dt * 1e6));
  const int64_t gap_before = gap_us;
  auto advance = [&] {  // one tick of simulated time without a supervisor: the legs' timers run
    now_us += dt_us;
    gap_us += dt_us;
    for (LegNode* l : legs)
      if (l) l->poll(now_us);
    lcm.dispatch_all();
  };
  event(event_t::KIND_FAULT_INJECTED, k, "faults[" + std::to_string(f.index) + "]: kill supervisor (simulated)");
  slot.reset();
  event(event_t::KIND_PROCESS_DIED, k, "supervisor killed (simulated): every leg holds");
  lcm.dispatch_all();
  const int64_t gap_ticks = std::max<int64_t>(1, std::llround(backoff_s / dt));
  for (int64_t n = 0; n < gap_ticks; ++n) advance();
  options.rebuild = true;
  slot.emplace(lcm, options, clock);
  event(event_t::KIND_PROCESS_RESTARTED, k, "supervisor restarted (a fresh node): rebuilding");
  lcm.dispatch_all();
  // it asks the recorder and takes the states the holding legs send; they hold after at most
  // max(miss_limit ticks, 250 ms) without LEG_COMMAND, so 10 s of simulated time is ample
  const int64_t limit = std::llround(10.0 / dt);
  for (int64_t n = 0;; ++n) {
    slot->start();
    lcm.dispatch_all();
    if (slot->started() && !slot->failed()) break;
    if (slot->failed() || n > limit) {
      std::fprintf(stderr, "asv_sim: the restarted supervisor cannot rebuild: %s\n",
                   slot->failed() ? slot->failure().c_str() : ("no " + slot->rebuild_missing()).c_str());
      return false;
    }
    advance();
  }
  std::fprintf(stderr,
               "asv_sim: t = %.2f s: supervisor killed (simulated), restarted %.2f s later, %s at tick %lld "
               "%.2f s after the kill\n",
               k * dt, gap_ticks * dt, slot->rebuilt() ? "rebuilt" : "started afresh",
               static_cast<long long>(slot->rebuilt_tick()), (gap_us - gap_before) * 1e-6);
  return true;
}

}  // namespace asv
