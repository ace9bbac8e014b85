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
  subs_.on_raw("LEG_COMMAND", [this](const lcm::ReceiveBuffer* rb, const std::string&) {
    const auto* p = static_cast<const uint8_t*>(rb->data);
    held_command_.assign(p, p + rb->data_size);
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
  if (!held_command_.empty()) {
    leg_command_t c;
    if (c.decode(held_command_.data(), 0, static_cast<int>(held_command_.size())) ==
        static_cast<int>(held_command_.size())) {
      h.have_leg_command = true;
      h.leg_command = c;
    }
  }
  publish(lcm_, "REBUILD_HELD", h);
}

}  // namespace asv
