// A babbling node (docs/legbus.md "Faults"): a node whose controller floods the bus with one identifier, 8 data
// bytes back to back. On a CAN bus a lower identifier wins arbitration, so while the flood lasts every frame with
// a higher identifier waits (starves) and every frame with a lower one waits at most for the babble frame already
// on the wire. Pure: fill() returns the frames to queue now so that the flood keeps the bus busy up to a horizon
// (the end of the tick), counted from where the frames it queued before end; a bus transmits them in
// arbitration order (the inproc bus in simulated time, the udp arbiter at the bitrate).
#pragma once

#include <cstdint>
#include <vector>

#include "asv/legbus/can_frame.hpp"

namespace asv::legbus {

class Babbler {
 public:
  // `id`: the 11-bit identifier it floods (0x000..0x7FF); `bitrate` [bit/s] of its bus. Throws
  // std::invalid_argument otherwise.
  Babbler(uint32_t id, double bitrate);
  // The flood from `now` [s] for `duration` [s] (> 0); a new start replaces the old one.
  void start(double now, double duration);
  void stop() { end_ = -1.0; }
  bool active(double now) const { return now < end_; }
  // Frames to queue at `now` [s] so that the flood occupies the bus until min(horizon, its end).
  void fill(double now, double horizon, std::vector<CanFrame>& out);

  uint32_t id() const { return id_; }
  double frame_time() const { return frame_time_; }  // [s] one babble frame, worst-case stuffing
  double end() const { return end_; }
  uint64_t sent() const { return sent_; }

 private:
  uint32_t id_;
  double frame_time_;
  double end_ = -1.0;
  double queued_until_ = 0.0;  // the end of the last frame it queued, were it transmitted back to back
  uint64_t sent_ = 0;
};

}  // namespace asv::legbus
