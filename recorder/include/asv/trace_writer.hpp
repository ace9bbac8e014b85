// The trace: one CSV row per tick (format in docs/trace_format.md). Numbers in shortest
// round-trip form (asv/number_text.hpp), so equal runs give byte-identical files.
#pragma once

#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include "asv/body_state_t.hpp"
#include "asv/leg_state_t.hpp"

namespace asv {

std::string trace_header();
std::string trace_row(const body_state_t& body, const std::array<leg_state_t, 6>& legs);

class TraceWriter {
 public:
  // Opens (truncates) `path`; throws std::runtime_error naming the path when it cannot.
  explicit TraceWriter(const std::string& path);
  ~TraceWriter();
  TraceWriter(const TraceWriter&) = delete;
  TraceWriter& operator=(const TraceWriter&) = delete;
  void write(const body_state_t& body, const std::array<leg_state_t, 6>& legs);
  void close();  // flushes; throws on a write error
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<char> buffer_;  // stdio buffer (glibc ignores the size of a NULL buffer)
  std::FILE* f_ = nullptr;
};

}  // namespace asv
