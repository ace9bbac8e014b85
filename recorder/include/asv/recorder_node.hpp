// The recorder: writes the trace row of tick k once BODY_STATE k and all six LEG_STATE_n k are in,
// acknowledges the tick (TICK_ACK, lockstep), keeps the run summary, and with a log path writes
// every message it receives, on every channel, to a lossless LCM event log (lcm::LogFile). With the leg bus, the
// frames it is given go into that log too, on the log-only channel CAN_FRAME (docs/legbus.md "The frame log").
#pragma once

#include <array>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "asv/body_state_t.hpp"
#include "asv/can_frame_t.hpp"
#include "asv/input_checks.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/leg_actuators_t.hpp"
#include "asv/leg_command_t.hpp"
#include "asv/leg_state_t.hpp"
#include "asv/rebuild_request_t.hpp"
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
  // The physical plant is on (asv_vehicle --plant mujoco): rows end with the plant group (docs/trace_format.md)
  // from PLANT_STATE of the row's tick, which the vehicle publishes after BODY_STATE: row k (and the TICK_ACK) waits
  // for it, or for the next tick's row (then with the newest PLANT_STATE; zeros before the first).
  bool plant = false;
  // A law other than the listing's is on: the trace gets the law group (docs/trace_format.md), from LAW_STATE of the
  // row's tick (the supervisor publishes it before BODY_STATE), and the summary the laws' figures.
  bool law_group = false;
  // The supervisor's dynamics estimate is on (--dynamics): the trace gets the dyn group (docs/trace_format.md), from
  // DYNAMICS of the row's tick (the supervisor publishes it before BODY_STATE), and the summary its figures.
  bool dynamics = false;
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

  // The process set's flush policy (recording_health.cpp, docs/reliability.md "Recordings that
  // survive"): the process calls flush() every 0.5 s of wall clock, so a recorder killed with
  // SIGKILL leaves a trace and a log that end at a complete row / event at most that long before.
  // A write that fails (a full disk) cuts that file back to what the last flush left, stops it and
  // publishes an ERROR EVENT (KIND_RECORDING) naming the file and the error; the set walks on.
  void flush();
  bool trace_failed() const { return trace_ && trace_->error() != 0; }
  bool log_failed() const { return log_error_ != 0; }

 private:
  using Ticks = TickAssembler<body_state_t, leg_state_t, 6>;
  void on_tick(const Ticks::Tick& t);
  void write_row(const body_state_t& b, const std::array<leg_state_t, 6>& legs);
  void emit_row(const body_state_t& b, const std::array<leg_state_t, 6>& legs);
  void on_plant(const plant_state_t& p);  // the plant group: a held row gets its PLANT_STATE
  // The holder of the supervisor's last output (held_state.cpp, docs/fault_tolerance.md "Supervisor
  // restart"): the last BODY_STATE and LEG_COMMAND, re-sent on REBUILD_HELD when a restarted
  // supervisor asks on REBUILD_REQUEST.
  void hold_supervisor_output();
  void on_rebuild_request(const rebuild_request_t& r);
  // each leg's LEG_ACTUATORS of `tick`, else its newest (late or missing; zeros before the first)
  std::array<leg_actuators_t, 6> actuators_of(int64_t tick) const;

  TransportRef lcm_;  // the transport (transport.hpp)
  RecorderOptions opt_;
  Clock clock_;
  MessageCounters counters_;
  TickStreamGuard guard_{counters_};  // hostile input (input_checks.hpp; docs/security.md)
  Subscriptions subs_;
  std::unique_ptr<TraceWriter> trace_;
  // the plant group: the newest PLANT_STATE, and the row waiting for its tick's
  plant_state_t plant_state_{};
  struct HeldRow {
    body_state_t body;
    std::array<leg_state_t, 6> legs;
  };
  std::optional<HeldRow> held_;
  std::unique_ptr<lcm::LogFile> log_;
  Ticks ticks_;
  // the leg bus: each leg's LEG_ACTUATORS of the last kActuatorSlots ticks, by tick modulo kActuatorSlots
  static constexpr std::size_t kActuatorSlots = 8;
  std::array<std::array<leg_actuators_t, kActuatorSlots>, 6> actuators_{};
  std::array<int64_t, 6> newest_actuators_{-1, -1, -1, -1, -1, -1};  // tick of each leg's newest, -1: none yet
  // the laws: LAW_STATE of the last kLawSlots ticks, by tick modulo kLawSlots
  static constexpr std::size_t kLawSlots = 8;
  std::array<law_state_t, kLawSlots> law_{};
  std::array<dynamics_t, kLawSlots> dyn_{};  // the dyn group: DYNAMICS of the last ticks, the same way
  RunSummary summary_;
  int64_t rows_ = 0, logged_ = 0, late_rows_ = 0, frames_logged_ = 0;
  std::vector<uint8_t> frame_buf_;
  bool run_finished_ = false;
  // recording_health.cpp
  void fail_log(int err);
  void check_health();
  void report_failure(const std::string& path, const std::string& what, int err, int64_t kept);
  int log_error_ = 0;
  int64_t log_kept_ = 0;
  bool trace_reported_ = false;
  // held_state.cpp
  std::optional<body_state_t> held_body_;
  std::optional<leg_command_t> held_command_;  // the newest LEG_COMMAND that continues the stream
  static constexpr int64_t kMaxAhead = 1000;   // as the assembler's window (tick_assembler.hpp)
  int64_t last_answer_us_ = -1;
};

}  // namespace asv
