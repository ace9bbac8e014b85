// The supervisor's checks of hostile but well-formed input (docs/security.md): what content can
// tell from the set's own messages, refused and counted per reason before the node acts on it.
#include <unistd.h>

#include <cmath>

#include "asv/input_checks.hpp"
#include "asv/process.hpp"
#include "asv/supervisor_node.hpp"

namespace asv {

namespace {
using R = input_rejections_t;
}

bool SupervisorNode::admit_leg_state(int leg, const leg_state_t& m) {
  const InputVerdict v = check_leg_state_message(m, leg, InputContext{opt_.walk.dt, clock_()});
  if (!v.ok()) {
    counters_.reject(v.reason);
    det_.invalid_state(leg, m.tick, v.why);  // faults the leg only if the tick ends without a valid state
    return false;
  }
  // a state for a tick the supervisor has not begun, or older than its copy of the leg: a replay or
  // a foreign sender; a second state for the current tick: a copy (the first one counts)
  if (m.tick > sup_.tick()) return counters_.reject(R::REASON_TICK_AHEAD), false;
  if (m.tick < sup_.leg(leg).tick) return counters_.reject(R::REASON_TICK_OLD), false;
  if (m.tick == sup_.tick() && det_.leg(leg).in) return counters_.reject(R::REASON_DUPLICATE), false;
  return true;
}

bool SupervisorNode::admit_event(const event_t& m) {
  const InputVerdict v = check_event_message(m, InputContext{0.0, clock_()});
  if (!v.ok()) return counters_.reject(v.reason), false;
  return true;
}

bool SupervisorNode::admit_heartbeat(const heartbeat_t& h) {
  const InputVerdict v = check_heartbeat_message(h, InputContext{0.0, clock_()});
  if (!v.ok()) return counters_.reject(v.reason), false;
  const std::string name = get_text(h.name);
  if (name == opt_.name && h.pid != static_cast<int32_t>(::getpid()))
    return counters_.reject(R::REASON_IMPERSONATION), false;
  const int r = pids_.heard(name, h.pid, h.seq, monotonic_us());
  if (r >= 0) return counters_.reject(r), false;
  return true;
}

bool SupervisorNode::admit_ack(const tick_ack_t& m) {
  const InputVerdict v = check_tick_ack_message(m, InputContext{0.0, clock_()});
  if (!v.ok()) return counters_.reject(v.reason), false;
  const std::string node = get_text(m.node);
  bool ours = false;
  for (const auto& n : opt_.ack_nodes) ours = ours || n == node;
  if (!ours) return counters_.reject(R::REASON_FOREIGN), false;
  if (m.tick > sup_.tick()) return counters_.reject(R::REASON_TICK_AHEAD), false;
  if (m.tick < sup_.tick()) return counters_.reject(R::REASON_TICK_OLD), false;
  if (acks_in_.count(node)) return counters_.reject(R::REASON_DUPLICATE), false;
  return true;
}

}  // namespace asv
