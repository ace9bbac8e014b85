// Lockstep with a participant that died (docs/reliability.md "Recordings that survive"): the
// recorder (or another --ack participant) acknowledges every tick; when its TICK_ACK is missing and
// its HEARTBEAT has stopped, the supervisor waits for its restart up to ack_restart_wait_us, then
// goes on without that acknowledgement and reports the gap. A participant that is alive (its
// HEARTBEAT goes on) and does not acknowledge still fails the run, as before.
#include "asv/process.hpp"
#include "asv/supervisor_node.hpp"

namespace asv {

namespace {
constexpr int64_t kDeadUs = 200000;  // no HEARTBEAT for 2 periods (10 Hz): it has died
}

void SupervisorNode::note_participant(const std::string& name, int64_t pid) {
  for (const auto& n : opt_.ack_nodes) {
    if (n != name) continue;
    const int64_t now = monotonic_us();
    const auto it = participant_hb_.find(name);
    if (it != participant_hb_.end() && it->second.second != pid) restarted_us_[name] = now;  // a new process
    participant_hb_[name] = {now, pid};
  }
}

bool SupervisorNode::acks_complete() {
  for (const auto& n : opt_.ack_nodes)
    if (!acks_in_.count(n) && !absent_.count(n)) return false;
  gap_since_us_ = -1;  // the tick is complete: no gap (any more)
  last_complete_us_ = monotonic_us();
  // an absent participant heard again (a new process) is awaited from the next tick on
  for (auto it = absent_.begin(); it != absent_.end();) {
    const auto hb = participant_hb_.find(*it);
    if (hb != participant_hb_.end() && hb->second.second != gap_pid_[*it])
      it = absent_.erase(it);
    else
      ++it;
  }
  return true;
}

bool SupervisorNode::ack_gap(int64_t now) {
  if (opt_.ack_restart_wait_us <= 0) return false;
  std::vector<std::string> missing;
  for (const auto& n : opt_.ack_nodes)
    if (!acks_in_.count(n) && !absent_.count(n)) missing.push_back(n);
  if (missing.empty()) return false;
  for (const auto& n : missing)
    if (!participant_hb_.count(n)) return false;  // never heard: nothing to wait for
  if (gap_since_us_ < 0) {
    gap_since_us_ = now;
    for (const auto& n : missing) gap_pid_[n] = participant_hb_[n].second;
  }
  // each missing participant: back (a new pid), dead (its HEARTBEAT stopped), or alive (still beating)
  bool all_back = true;
  for (const auto& n : missing) {
    const auto& hb = participant_hb_[n];
    // back: a new process since the last complete tick (it cannot acknowledge this one: it missed it)
    const auto r = restarted_us_.find(n);
    const bool back = r != restarted_us_.end() && r->second > last_complete_us_;
    const bool dead = !back && now - hb.first > kDeadUs;
    if (!back && !dead) {
      // alive and not acknowledging: a failure once it has gone on beating for a heartbeat timeout (it may
      // also be dying right now: a kill in the middle of the tick)
      if (now - gap_since_us_ > opt_.heartbeat_timeout_us) {
        gap_since_us_ = -1;
        return false;
      }
      return true;
    }
    all_back = all_back && back;
  }
  if (!all_back && now - gap_since_us_ < opt_.ack_restart_wait_us) return true;  // waiting for the restart
  std::string text = "tick " + std::to_string(sup_.tick()) + ": no TICK_ACK from ";
  std::string how;
  for (const auto& n : missing) {
    text += n + " ";
    const auto rs = restarted_us_.find(n);
    const bool back = rs != restarted_us_.end() && rs->second > last_complete_us_;
    how += (how.empty() ? "" : "; ") + n +
           (back ? " restarted (pid " + std::to_string(participant_hb_[n].second) + ")"
                 : " not back within " + std::to_string(opt_.ack_restart_wait_us / 1000) +
                       " ms: not awaited until its HEARTBEAT returns");
    if (back)
      acks_in_.insert(n);
    else
      absent_.insert(n);
  }
  text += "(its HEARTBEAT stopped: it died); " + how + "; going on after " +
          std::to_string((now - tick_started_us_) / 1000) +
          " ms without its acknowledgement: this tick is missing from its recording";
  ++ack_gaps_;
  gap_since_us_ = -1;
  event(event_t::SEV_WARNING, event_t::KIND_TIMEOUT, 0, text);
  tick_started_us_ = now;
  check_complete();
  return true;
}

}  // namespace asv
