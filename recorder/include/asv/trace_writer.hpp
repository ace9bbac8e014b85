// The trace: one CSV row per tick (format in docs/trace_format.md). Numbers in shortest
// round-trip form (asv/number_text.hpp), so equal runs give byte-identical files.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "asv/body_state_t.hpp"
#include "asv/dynamics_t.hpp"
#include "asv/law_state_t.hpp"
#include "asv/leg_actuators_t.hpp"
#include "asv/leg_state_t.hpp"
#include "asv/plant_state_t.hpp"

namespace asv {

// `bus`: with the leg bus's group after the base columns; `law`: with the law group after that
// (docs/trace_format.md "Group order"). The plant group comes last (plant_header()).
std::string trace_header(bool bus = false, bool law = false);
// The plant group (docs/trace_format.md "The plant group"): its header ",plant_x,..." and one row's ",v,v,...".
std::string plant_header();
void append_plant_columns(std::string& row, const plant_state_t& plant);
std::string trace_row(const body_state_t& body, const std::array<leg_state_t, 6>& legs);
// The bus group of one row: ",v,v,..." (appended to trace_row() before its newline).
void append_bus_columns(std::string& row, const std::array<leg_actuators_t, 6>& actuators);
// The law group of one row (docs/trace_format.md "The law group"), appended after the bus group.
void append_law_columns(std::string& row, const law_state_t& law);

// Rows are formatted and written on a second thread, in order (the file is the same byte for
// byte); write() only copies the tick's states, wakes that thread for batches of rows, and waits
// when it is far behind. close() writes the rest.
class TraceWriter {
 public:
  // Opens (truncates) `path`; throws std::runtime_error naming the path when it cannot.
  // `bus`: rows carry the leg bus's group (write() with the actuators).
  // `law`: rows carry the law group (write() with the tick's LAW_STATE).
  // `plant`: rows end with the plant group (write() with the tick's PLANT_STATE).
  // `dyn`: rows end with the dyn group, after the plant group (write() with the tick's DYNAMICS).
  explicit TraceWriter(const std::string& path, bool bus = false, bool law = false, bool plant = false,
                       bool dyn = false);
  ~TraceWriter();
  TraceWriter(const TraceWriter&) = delete;
  TraceWriter& operator=(const TraceWriter&) = delete;
  void write(const body_state_t& body, const std::array<leg_state_t, 6>& legs);
  void write(const body_state_t& body, const std::array<leg_state_t, 6>& legs,
             const std::array<leg_actuators_t, 6>& actuators);
  // Any group: `actuators` with the bus group on, `law` with the law group on, `plant` with the plant group on
  // (zeros where null).
  void write(const body_state_t& body, const std::array<leg_state_t, 6>& legs,
             const std::array<leg_actuators_t, 6>* actuators, const law_state_t* law,
             const plant_state_t* plant = nullptr, const dynamics_t* dyn = nullptr);
  void close();  // writes every row, flushes; throws on a write error
  const std::string& path() const { return path_; }
  // The process set's flush policy (docs/reliability.md "Recordings that survive"; trace_flush.cpp):
  // flush() has the formatting thread write every row so far and hand it to the kernel, so a
  // killed recorder leaves a file that ends at a complete row. A write that fails (a full disk)
  // cuts the file back to the end of the last row that reached it and stops the trace: error() is
  // then the errno (0: none), and close() no longer throws for it.
  void flush();
  int error() const { return error_.load(); }
  int64_t bytes_kept() const { return kept_.load(); }  // the file's length after the last good flush

 private:
  struct Row {
    body_state_t body;
    std::array<leg_state_t, 6> legs;
  };
  static constexpr std::size_t kMaxPending = 4096;  // rows waiting for the formatting thread
  static constexpr std::size_t kWakeBatch = 256;    // rows that wake it when it waits
  void run();                                       // the formatting thread
  void stop();

  void push(const body_state_t& body, const std::array<leg_state_t, 6>& legs,
            const std::array<leg_actuators_t, 6>* actuators, const law_state_t* law = nullptr,
            const plant_state_t* plant = nullptr, const dynamics_t* dyn = nullptr);

  std::string path_;
  bool bus_ = false, law_ = false;
  std::vector<char> buffer_;  // stdio buffer (glibc ignores the size of a NULL buffer)
  std::FILE* f_ = nullptr;
  std::mutex mutex_;
  std::condition_variable wake_, room_;
  std::vector<Row> pending_;
  std::vector<std::array<leg_actuators_t, 6>> pending_bus_;  // the bus group of each pending row (bus_ only)
  std::vector<law_state_t> pending_law_;                     // the law group of each pending row (law_ only)
  bool plant_ = false;
  std::vector<plant_state_t> pending_plant_;  // the plant group of each pending row (plant_ only)
  bool dyn_ = false;
  std::vector<dynamics_t> pending_dyn_;  // the dyn group of each pending row (dyn_ only)
  bool stopping_ = false, idle_ = false;
  bool flush_ = false;  // flush() asked: the thread writes what is pending and flushes (trace_flush.cpp)
  void sync_to_disk();  // on the formatting thread
  std::atomic<int> error_{0};
  std::atomic<int64_t> kept_{0};
  std::thread thread_;
};

}  // namespace asv
