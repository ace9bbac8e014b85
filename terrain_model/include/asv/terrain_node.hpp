// The terrain model: serves the ground the vehicle walks on (TERRAIN). Level ground now: the
// plane z = 0 with the thesis's green-and-white checkerboard of 1 m squares.
#pragma once

#include <functional>
#include <lcm/lcm-cpp.hpp>

#include "asv/lcm_glue.hpp"
#include "asv/terrain_t.hpp"

namespace asv {

terrain_t level_checkerboard(int64_t seq, int64_t utime);

class TerrainNode {
 public:
  using Clock = std::function<int64_t()>;
  explicit TerrainNode(TransportRef transport, Clock clock = wall_clock_us);
  void publish_now();  // publish TERRAIN once
  // Publishes at `period_us` of wall clock; call from the process's loop.
  void poll(int64_t now_us, int64_t period_us = 1000000);

 private:
  TransportRef lcm_;  // the transport (transport.hpp)
  Clock clock_;
  int64_t seq_ = 0;
  int64_t last_us_ = 0;
};

}  // namespace asv
