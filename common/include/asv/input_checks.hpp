// Checks of messages that decode well but may still be hostile (docs/security.md): the content a
// receiver can judge without keys. Every receiver of the set calls these in one place per channel
// and counts what it refuses per reason (input_rejections_t.REASON_*, published next to its
// HEARTBEAT on INPUT_REJECTIONS). Pure: the receiver passes its clock and what it knows of the run.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>

#include "asv/body_state_t.hpp"
#include "asv/event_t.hpp"
#include "asv/heartbeat_t.hpp"
#include "asv/input_rejections_t.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/leg_command_t.hpp"
#include "asv/leg_state_t.hpp"
#include "asv/tick_ack_t.hpp"

namespace asv {

// Nothing wrong, or the reason (input_rejections_t.REASON_*) and a sentence naming the field.
struct InputVerdict {
  int reason = -1;
  std::string why;
  bool ok() const { return reason < 0; }
  static InputVerdict refuse(int r, std::string w) { return InputVerdict{r, std::move(w)}; }
};

// What the receiver knows when it judges a message.
struct InputContext {
  double dt = 0.0;      // the run's tick [s] (0: not known yet; then t and dt are not checked)
  int64_t now_us = -1;  // the receiver's clock in the messages' time base (< 0: utime not checked)
};

// Limits of a plausible message (docs/security.md "What content can reject").
constexpr double kMaxCoordinate = 1e6;                   // |earth coordinate| [m]
constexpr double kMaxBodyCoordinate = 10.0;              // |foot in the body frame| [m]
constexpr double kMaxRate = 1e3;                         // |body rate| [m/s, rad/s]
constexpr int64_t kMaxFutureUs = 24LL * 3600 * 1000000;  // utime at most a day ahead of the receiver's clock
constexpr int64_t kMaxTickAhead = 100000;                // a LEG_COMMAND at most this many ticks past the last one

// A fixed-size text field as every sender of the set writes it (set_text: NUL-terminated).
template <std::size_t N>
bool text_terminated(const int8_t (&s)[N]) {
  for (std::size_t i = 0; i < N; ++i)
    if (s[i] == 0) return true;
  return false;
}

// Positions and joints all finite (NaN: what a garbled leg sends).
bool leg_state_finite(const leg_state_t& l);

// Counts a refusal in `c` (its reason); true when the message may be used.
inline bool admit(MessageCounters& c, const InputVerdict& v) {
  if (!v.ok()) c.reject(v.reason);
  return v.ok();
}

// utime not negative and not far ahead of the receiver's clock; t == tick x dt when dt is known.
InputVerdict check_times(int64_t utime, int64_t tick, double t, const InputContext& c);

InputVerdict check_body_state(const body_state_t& m, const InputContext& c);
// Content of a leg state on LEG_STATE_<channel_leg> (the tick's relation to the run is the receiver's).
InputVerdict check_leg_state_message(const leg_state_t& m, int channel_leg, const InputContext& c);
// Content of a LEG_COMMAND besides what leg_tick_command checks: tick >= 1, times, dt the run's.
InputVerdict check_leg_command_message(const leg_command_t& m, const InputContext& c);
InputVerdict check_event_message(const event_t& m, const InputContext& c);
InputVerdict check_heartbeat_message(const heartbeat_t& m, const InputContext& c);
InputVerdict check_tick_ack_message(const tick_ack_t& m, const InputContext& c);

// The process names of the set (docs/processes.md): supervisor, leg1..leg6, terrain, recorder,
// vehicle, display, arbiter, arbiter1..arbiter6.
bool is_set_process(const std::string& name);

// Which pid speaks for a name (docs/security.md "Whose heartbeat"): the first pid heard for a name
// is its pid; another pid under that name is taken once the bound one has been silent for
// `rebind_after_us` (a restarted process); before that it is an impersonation. A heartbeat of the
// bound pid whose seq is not above the last one is a replay.
class PidBinding {
 public:
  explicit PidBinding(int64_t rebind_after_us = 300000) : rebind_after_us_(rebind_after_us) {}
  // -1: the heartbeat speaks for `name`; else the reason it does not (REASON_IMPERSONATION: a
  // second live pid; REASON_TICK_OLD: a replay).
  int heard(const std::string& name, int64_t pid, int64_t seq, int64_t now_us);

 private:
  struct Bound {
    int64_t pid = 0;
    int64_t last_us = 0;
    int64_t seq = 0;
  };
  int64_t rebind_after_us_;
  std::map<std::string, Bound> bound_;
};

// The checks of the BODY_STATE + LEG_STATE_n + EVENT stream that the recorder and the display
// assemble (tick_assembler.hpp): content, and the run's dt as the first BODY_STATE taken says.
class TickStreamGuard {
 public:
  explicit TickStreamGuard(MessageCounters& counters) : c_(counters) {}
  // A head that may go to the assembler.
  bool body(const body_state_t& b, int64_t now_us);
  // A leg state on `channel` (LEG_STATE_<n>): -1 refused; else its slot n-1, with *valid false
  // when it carries NaN (a garbled leg's state: recorded as the leg sent it, but never in place of
  // a valid copy; TickAssembler::part).
  int leg(const leg_state_t& l, const std::string& channel, int64_t now_us, bool* valid);
  // A LEG_COMMAND by content (check_leg_command_message, with the run's dt once a head was taken).
  bool command(const leg_command_t& m, int64_t now_us);
  // An EVENT the node may take as fact: well formed and from `from` (the supervisor, for
  // KIND_RUN_FINISHED); others are still shown or logged, never acted on.
  bool event_from(const event_t& e, const std::string& from, int64_t now_us);

 private:
  MessageCounters& c_;
  double dt_ = 0.0;
};

// At most `burst` refusal EVENTs at once and one per `period_us` after that, so that a flood of
// refused messages cannot flood the log: allow(now) says whether this one gets its EVENT;
// take_suppressed() how many did not since the last allowed one.
class EventBudget {
 public:
  explicit EventBudget(int burst = 5, int64_t period_us = 1000000) : burst_(burst), period_us_(period_us) {}
  bool allow(int64_t now_us);
  int64_t take_suppressed() {
    const int64_t n = suppressed_;
    suppressed_ = 0;
    return n;
  }

 private:
  int burst_;
  int64_t period_us_;
  double tokens_ = -1.0;
  int64_t last_us_ = 0;
  int64_t suppressed_ = 0;
};

}  // namespace asv
