// A scenario's {"fault": "kill", "target": "supervisor"} in asv_sim (docs/fault_tolerance.md
// "Supervisor restart"): the supervisor node is destroyed (nothing of it survives), the legs hold
// on the simulated clock for the scenario's restart_backoff, and a fresh node with `rebuild` takes
// its place: it asks the recorder for the held BODY_STATE / LEG_COMMAND, takes each leg's state as
// the holding legs send it, and stands after the dead node's last tick; the simulator's next
// next_tick() walks on. Simulated time goes on during the gap (`gap_us`); tick numbers do not.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "asv/leg_node.hpp"
#include "asv/scenario.hpp"
#include "asv/supervisor_node.hpp"
#include "asv/transport.hpp"

namespace asv {

// Checks a scenario's kills of the supervisor for asv_sim: the simulator restarts a killed supervisor
// (`auto_restart` false would leave nothing to run the set) and not on the leg bus. 0, or 2 with the
// message on stderr.
int check_supervisor_kills(const Scenario& sc, bool leg_bus);

struct SimSupervisorRestart {
  Transport& lcm;
  std::optional<SupervisorNode>& slot;  // the simulator's supervisor
  SupervisorOptions options;            // the dead node's; `rebuild` is set for the new one
  std::function<int64_t()> clock;       // simulated time [us]
  int64_t& now_us;                      // the simulator's clock, advanced through the gap
  int64_t& gap_us;                      // simulated time without a supervisor, so far
  double dt = 0.01;
  double backoff_s = 0.5;  // the scenario's restart_backoff
  std::vector<LegNode*> legs;
  using Event = std::function<void(int16_t kind, int64_t tick, const std::string& text)>;
  // The kill of fault `f` after tick k; false (with the reason on stderr) when the new node
  // could not rebuild.
  bool run(const ScenarioFault& f, int64_t k, const Event& event);
};

}  // namespace asv
