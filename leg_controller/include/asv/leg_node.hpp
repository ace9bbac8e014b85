// One leg controller (leg N of 6): on each LEG_COMMAND it runs the leg's foot trajectory and
// inverse kinematics (LegController) and publishes LEG_STATE_N.
#pragma once

#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <string>

#include "asv/lcm_glue.hpp"
#include "asv/leg_command_t.hpp"
#include "asv/walk_cycle.hpp"

namespace asv {

class LegNode {
 public:
  using Clock = std::function<int64_t()>;
  LegNode(lcm::LCM& lcm, int leg, Clock clock = wall_clock_us);
  int leg() const { return ctl_.leg(); }
  int64_t last_tick() const { return last_tick_; }
  const MessageCounters& counters() const { return counters_; }

 private:
  void on_command(const leg_command_t& m);

  lcm::LCM& lcm_;
  Clock clock_;
  MessageCounters counters_;
  Subscriptions subs_;
  LegController ctl_;
  std::string channel_;
  int64_t last_tick_ = 0;
};

}  // namespace asv
