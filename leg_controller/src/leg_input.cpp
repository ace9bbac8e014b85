// The leg controller's checks of hostile but well-formed input (docs/security.md).
#include "asv/input_checks.hpp"
#include "asv/leg_node.hpp"

namespace asv {

namespace {
using R = input_rejections_t;
}

bool LegNode::admit_command(const leg_command_t& m) {
  const InputVerdict v = check_leg_command_message(m, InputContext{0.0, clock_()});
  if (!v.ok()) return counters_.reject(v.reason), false;
  if (!ctl_.has_state()) return true;  // a fresh process joins the run where it is
  // far ahead of the last command: no run skips that many ticks (a forged or corrupted tick)
  if (m.tick > last_tick_ + kMaxTickAhead) return counters_.reject(R::REASON_TICK_AHEAD), false;
  if (m.tick <= last_tick_) {
    // a reset restarts the count only as a fresh supervisor's tick 1, newer than the last command
    // (a replayed reset is older)
    if (m.reset && m.tick == 1 && m.utime >= last_cmd_utime_) return true;
    counters_.reject(m.tick == last_tick_ ? R::REASON_DUPLICATE : R::REASON_TICK_OLD);
    return false;
  }
  return true;
}

bool LegNode::admit_fault_inject(const fault_inject_t& m) {
  if (!text_terminated(m.source)) return counters_.reject(R::REASON_BAD_TEXT), false;
  if (opt_.allow_fault_injection) return true;
  counters_.reject(R::REASON_NOT_PERMITTED);
  if (refusal_events_.allow(mono_())) {
    const int64_t more = refusal_events_.take_suppressed();
    event(event_t::SEV_WARNING, event_t::KIND_FAULT_INJECTED,
          "FAULT_INJECT from '" + get_text(m.source) + "' ignored: started without --allow-fault-injection" +
              (more ? " (" + std::to_string(more) + " more refused since the last such event)" : ""));
  }
  return false;
}

}  // namespace asv
