// The recorder as the holder of the supervisor's last output (docs/fault_tolerance.md "Supervisor
// restart"): LCM keeps nothing, so a restarted supervisor asks (REBUILD_REQUEST) and the recorder,
// which hears every BODY_STATE and LEG_COMMAND anyway, answers with the last of each, unchanged
// (REBUILD_HELD). The legs' own states come from the legs, which keep sending them while they hold.
#include <cstring>

#include "asv/held_state_t.hpp"
#include "asv/leg_command_t.hpp"
#include "asv/recorder_node.hpp"

namespace asv {

void RecorderNode::hold_supervisor_output() {
  // only a command that passes the content checks and continues the stream: newer than the held one
  // and at most kMaxAhead past the newest BODY_STATE taken, or tick 1 of a fresh supervisor (newer in
  // time); a forged tick far ahead, a replay or NaN never becomes the state a supervisor rebuilds from
  subs_.on<leg_command_t>("LEG_COMMAND", [this](const leg_command_t& c, const std::string&) {
    if (!guard_.command(c, clock_())) return;
    const int64_t anchor = held_body_ ? held_body_->tick : 0;
    const bool fresh = c.tick == 1 && held_command_ && c.utime > held_command_->utime;
    const bool next = (!held_command_ || c.tick > held_command_->tick) && c.tick <= anchor + kMaxAhead;
    if (!fresh && !next) {
      const bool old = held_command_ && c.tick <= held_command_->tick;
      counters_.reject(old ? input_rejections_t::REASON_TICK_OLD : input_rejections_t::REASON_TICK_AHEAD);
      return;
    }
    held_command_ = c;
  });
  subs_.on<rebuild_request_t>("REBUILD_REQUEST",
                              [this](const rebuild_request_t& r, const std::string&) { on_rebuild_request(r); });
}

void RecorderNode::on_rebuild_request(const rebuild_request_t& r) {
  // at most one answer per 50 ms (a flood of requests does not become a flood of answers); the
  // supervisor asks again every 100 ms until it has one
  const int64_t now = clock_();
  if (last_answer_us_ >= 0 && now >= last_answer_us_ && now - last_answer_us_ < 50000) {
    ++counters_.rejected;
    return;
  }
  last_answer_us_ = now;
  held_state_t h{};
  h.utime = now;
  set_text(h.holder, opt_.name);
  h.request_seq = r.seq;
  std::memcpy(h.requester, r.process, sizeof h.requester);
  if (held_body_) {
    h.have_body_state = true;
    h.body_state = *held_body_;
  }
  if (held_command_) {
    h.have_leg_command = true;
    h.leg_command = *held_command_;
  }
  publish(lcm_, "REBUILD_HELD", h);
}

}  // namespace asv
