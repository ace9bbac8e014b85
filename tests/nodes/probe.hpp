// Test helper of the node tests: collects BODY_STATE, EVENT and LEG_STATE_n messages of an LCM
// handle (memq://) for the assertions.
#pragma once

#include <lcm/lcm-cpp.hpp>
#include <string>
#include <vector>

#include "asv/body_state_t.hpp"
#include "asv/event_t.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/leg_state_t.hpp"

namespace asv::testing {

struct Probe {
  explicit Probe(lcm::LCM& lcm) : subs(lcm, counters) {
    subs.on<body_state_t>("BODY_STATE", [this](const body_state_t& b, const std::string&) { bodies.push_back(b); });
    subs.on<event_t>("EVENT", [this](const event_t& e, const std::string&) { events.push_back(e); });
    for (int leg = 1; leg <= 6; ++leg)
      subs.on<leg_state_t>(leg_state_channel(leg),
                           [this](const leg_state_t& l, const std::string&) { legs.push_back(l); });
  }
  int count(int16_t kind) const {
    int n = 0;
    for (const auto& e : events) n += e.kind == kind;
    return n;
  }
  MessageCounters counters;
  Subscriptions subs;
  std::vector<body_state_t> bodies;
  std::vector<event_t> events;
  std::vector<leg_state_t> legs;
};

}  // namespace asv::testing
