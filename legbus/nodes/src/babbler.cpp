#include "asv/legbus/babbler.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace asv::legbus {

Babbler::Babbler(uint32_t id, double bitrate) : id_(id) {
  if (id > 0x7FF)
    throw std::invalid_argument("babbler: the identifier is 11-bit, 0x000..0x7FF, got " + std::to_string(id));
  if (!(bitrate > 0.0) || !std::isfinite(bitrate))
    throw std::invalid_argument("babbler: the bitrate must be > 0 bit/s");
  frame_time_ = worst_case_frame_bits(8) / bitrate;
}

void Babbler::start(double now, double duration) {
  if (!(duration > 0.0) || !std::isfinite(duration))
    throw std::invalid_argument("babbler: the flood's duration must be > 0 s");
  end_ = now + duration;
  queued_until_ = now;
}

void Babbler::fill(double now, double horizon, std::vector<CanFrame>& out) {
  if (!active(now)) return;
  const double until = std::min(horizon, end_);
  queued_until_ = std::max(queued_until_, now);
  // a frame whenever the flood queued so far ends before `until` (one frame past a horizon inside a frame: the
  // node keeps one frame pending, as a babbling controller does)
  while (queued_until_ < until) {
    CanFrame f;
    f.id = id_;
    f.dlc = 8;
    for (int i = 0; i < 8; ++i) f.data[i] = 0xFF;
    out.push_back(f);
    queued_until_ += frame_time_;
    ++sent_;
  }
}

}  // namespace asv::legbus
