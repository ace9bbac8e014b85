// The fault-handling options that asv_sim and asv_supervisor share (docs/fault_tolerance.md):
// declared once, with their defaults. The command-line side is add_fault_options() in cli.hpp.
#pragma once

namespace asv {

// A leg is faulty at its N-th consecutive missed state; a leg controller holds after N ticks
// without LEG_COMMAND (with its --hold-timeout-ms).
constexpr int kDefaultMissLimit = 2;
constexpr int kMinMissLimit = 1, kMaxMissLimit = 1000;

struct FaultOptions {
  int miss_limit = kDefaultMissLimit;
  bool auto_resume = false;     // resume walking at once after a recovery
  bool no_containment = false;  // tests only: detect faults but keep walking
};

}  // namespace asv
