// The supervisor's DRIVER_COMMAND subscription: plain, or with a command key only signed (command_auth.hpp;
// docs/security.md "Authenticated commands").
#include "asv/command_auth.hpp"
#include "asv/supervisor_node.hpp"

namespace asv {

void SupervisorNode::subscribe_driver_commands() {
  if (opt_.command_key)
    auth_ = std::make_unique<CommandGate>(
        opt_.command_key, counters_,
        [this](const std::string& text) { event(event_t::SEV_WARNING, event_t::KIND_COMMAND_REJECTED, 0, text); },
        clock_);
  subscribe_command<driver_command_t>(subs_, auth_.get(), "DRIVER_COMMAND",
                                      [this](const driver_command_t& m) { on_driver_command(m); });
}

}  // namespace asv
