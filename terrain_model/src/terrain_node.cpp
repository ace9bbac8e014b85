#include "asv/terrain_node.hpp"

namespace asv {

terrain_t level_checkerboard(int64_t seq, int64_t utime) {
  terrain_t t{};
  t.utime = utime;
  t.seq = seq;
  t.kind = terrain_t::KIND_LEVEL;
  t.plane[0] = 0.0, t.plane[1] = 0.0, t.plane[2] = 1.0, t.plane[3] = 0.0;  // support.c: z = 0
  t.square_size = 1.0;
  t.color_a = 0x2e8b3a;  // green
  t.color_b = 0xf2f2f2;  // white
  t.grid_nx = 0, t.grid_ny = 0;
  t.grid_step = 0.0;
  return t;
}

TerrainNode::TerrainNode(TransportRef transport, Clock clock) : lcm_(std::move(transport)), clock_(std::move(clock)) {}

void TerrainNode::publish_now() {
  const int64_t now = clock_();
  publish(lcm_, "TERRAIN", level_checkerboard(++seq_, now));
  last_us_ = now;
}

void TerrainNode::poll(int64_t now_us, int64_t period_us) {
  if (seq_ == 0 || now_us - last_us_ >= period_us) publish_now();
}

}  // namespace asv
