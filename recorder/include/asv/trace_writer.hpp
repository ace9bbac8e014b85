// The trace: one CSV row per tick (format in docs/trace_format.md). Numbers in shortest
// round-trip form (asv/number_text.hpp), so equal runs give byte-identical files.
#pragma once

#include <array>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "asv/body_state_t.hpp"
#include "asv/leg_state_t.hpp"

namespace asv {

std::string trace_header();
std::string trace_row(const body_state_t& body, const std::array<leg_state_t, 6>& legs);

// Rows are formatted and written on a second thread, in order (the file is the same byte for
// byte); write() only copies the tick's states, wakes that thread for batches of rows, and waits
// when it is far behind. close() writes the rest.
class TraceWriter {
 public:
  // Opens (truncates) `path`; throws std::runtime_error naming the path when it cannot.
  explicit TraceWriter(const std::string& path);
  ~TraceWriter();
  TraceWriter(const TraceWriter&) = delete;
  TraceWriter& operator=(const TraceWriter&) = delete;
  void write(const body_state_t& body, const std::array<leg_state_t, 6>& legs);
  void close();  // writes every row, flushes; throws on a write error
  const std::string& path() const { return path_; }

 private:
  struct Row {
    body_state_t body;
    std::array<leg_state_t, 6> legs;
  };
  static constexpr std::size_t kMaxPending = 4096;  // rows waiting for the formatting thread
  static constexpr std::size_t kWakeBatch = 256;    // rows that wake it when it waits
  void run();                                       // the formatting thread
  void stop();

  std::string path_;
  std::vector<char> buffer_;  // stdio buffer (glibc ignores the size of a NULL buffer)
  std::FILE* f_ = nullptr;
  std::mutex mutex_;
  std::condition_variable wake_, room_;
  std::vector<Row> pending_;
  bool stopping_ = false, idle_ = false;
  std::thread thread_;
};

}  // namespace asv
