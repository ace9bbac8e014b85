// The recorder: writes the trace row of tick k once BODY_STATE k and all six LEG_STATE_n k are in,
// acknowledges the tick (TICK_ACK, lockstep), keeps the run summary, and with a log path writes
// every message it receives, on every channel, to a lossless LCM event log (lcm::LogFile). With the leg bus, the
// frames it is given go into that log too, on the log-only channel CAN_FRAME (docs/legbus.md "The frame log").
#pragma once

#include <array>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <string>
#include <vector>

#include "asv/body_state_t.hpp"
#include "asv/can_frame_t.hpp"
#include "asv/input_checks.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/leg_actuators_t.hpp"
#include "asv/leg_state_t.hpp"
#include "asv/run_summary.hpp"
#include "asv/tick_assembler.hpp"
#include "asv/trace_writer.hpp"

namespace asv {

struct RecorderOptions {
  std::string trace_path;  // empty: no trace
  std::string log_path;    // empty: no event log
  std::string name = "recorder";
  bool acknowledge = true;  // send TICK_ACK (lockstep participant)
  // Lockstep: row k once BODY_STATE k and the six leg states of k are in (a tick that went on
  // without some leg: at BODY_STATE k, with that leg's newest state). Realtime: row k when
  // BODY_STATE k arrives, with the newest state of a leg whose state for k is missing (late). No row
  // before every leg has reported once. Ticks are assembled by TickAssembler (asv/tick_assembler.hpp).
  bool lockstep = true;
  // The leg bus is on: the trace gets its bus group (docs/trace_format.md), from LEG_ACTUATORS_1..6 of the row's
  // tick. A leg controller publishes LEG_ACTUATORS_n k before LEG_STATE_n k, so a complete tick has them.
  bool leg_bus = false;
};

// The CAN_FRAME record of one frame delivered on bus `bus` at `utime_us` (docs/legbus.md "The frame log").
can_frame_t make_can_frame_record(const std::string& bus, int64_t utime_us, uint32_t id, bool extended, bool remote,
                                  uint8_t dlc, const uint8_t* data);

class RecorderNode {
 public:
  using Clock = std::function<int64_t()>;
  // Opens the outputs; throws std::runtime_error naming the path when one cannot be written.
  RecorderNode(TransportRef transport, RecorderOptions options, Clock clock = wall_clock_us);
  ~RecorderNode();
  void close();  // flush and close the outputs (throws on write errors)
  // One frame heard on a leg bus: written to the event log on channel CAN_FRAME with `f.utime` (its delivery
  // time) as the event's timestamp; never published. Without a log, nothing. Returns whether it was written.
  bool log_frame(const can_frame_t& f);
  int64_t frames_logged() const { return frames_logged_; }

  const RunSummary& summary() const { return summary_; }
  // The supervisor announced the end of the run (EVENT KIND_RUN_FINISHED).
  bool run_finished() const { return run_finished_; }
  int64_t rows_with_late_legs() const { return late_rows_; }
  int64_t rows() const { return rows_; }
  int64_t logged() const { return logged_; }
  const MessageCounters& counters() const { return counters_; }

 private:
  using Ticks = TickAssembler<body_state_t, leg_state_t, 6>;
  void on_tick(const Ticks::Tick& t);
  void write_row(const body_state_t& b, const std::array<leg_state_t, 6>& legs);
  // each leg's LEG_ACTUATORS of `tick`, else its newest (late or missing; zeros before the first)
  std::array<leg_actuators_t, 6> actuators_of(int64_t tick) const;

  TransportRef lcm_;  // the transport (transport.hpp)
  RecorderOptions opt_;
  Clock clock_;
  MessageCounters counters_;
  TickStreamGuard guard_{counters_};  // hostile input (input_checks.hpp; docs/security.md)
  Subscriptions subs_;
  std::unique_ptr<TraceWriter> trace_;
  std::unique_ptr<lcm::LogFile> log_;
  Ticks ticks_;
  // the leg bus: each leg's LEG_ACTUATORS of the last kActuatorSlots ticks, by tick modulo kActuatorSlots
  static constexpr std::size_t kActuatorSlots = 8;
  std::array<std::array<leg_actuators_t, kActuatorSlots>, 6> actuators_{};
  std::array<int64_t, 6> newest_actuators_{-1, -1, -1, -1, -1, -1};  // tick of each leg's newest, -1: none yet
  RunSummary summary_;
  int64_t rows_ = 0, logged_ = 0, late_rows_ = 0, frames_logged_ = 0;
  std::vector<uint8_t> frame_buf_;
  bool run_finished_ = false;
};

}  // namespace asv
