#include "asv/leg_node.hpp"

#include "asv/leg_state_t.hpp"
#include "asv/messages.hpp"

namespace asv {

LegNode::LegNode(lcm::LCM& lcm, int leg, Clock clock)
    : lcm_(lcm), clock_(std::move(clock)), subs_(lcm, counters_), ctl_(leg), channel_(leg_state_channel(leg)) {
  subs_.on<leg_command_t>("LEG_COMMAND", [this](const leg_command_t& m, const std::string&) { on_command(m); });
}

void LegNode::on_command(const leg_command_t& m) {
  // a command for a tick already done (duplicate, or late) is ignored; a reset restarts the count
  if (m.tick <= last_tick_ && !m.reset && ctl_.has_state()) return;
  std::string why;
  const auto cmd = leg_tick_command(m, ctl_.leg(), thesis::kDeltaTime, &why);
  if (!cmd) {
    ++counters_.rejected;
    return;
  }
  const LegTickResult r = ctl_.step(*cmd);
  last_tick_ = m.tick;
  publish(lcm_, channel_, make_leg_state(ctl_.leg(), r, m.tick, m.t, leg_state_t::MODE_WALKING, clock_()));
}

}  // namespace asv
