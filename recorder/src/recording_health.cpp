// The recorder's flush policy and what it does when a file cannot be written (docs/reliability.md
// "Recordings that survive"): recording is not control, so a full disk stops that file cleanly
// (cut back to its last complete row / event), is reported, and the set walks on.
#include <stdio_ext.h>  // __fpurge (glibc)
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "asv/event_t.hpp"
#include "asv/messages.hpp"
#include "asv/recorder_node.hpp"

namespace asv {

void RecorderNode::flush() {
  if (trace_) trace_->flush();  // the formatting thread writes and flushes the rows so far
  if (log_ && !log_error_) {
    std::FILE* f = log_->getFilePtr();
    if (std::fflush(f) == 0 && !std::ferror(f))
      log_kept_ = static_cast<int64_t>(::ftello(f));
    else
      fail_log(errno ? errno : EIO);
  }
  check_health();
}

void RecorderNode::fail_log(int err) {
  if (log_error_ || !log_) return;
  // what reached the file may end inside an event: drop the buffer, cut back to the last flush
  std::FILE* f = log_->getFilePtr();
  __fpurge(f);
  if (::ftruncate(::fileno(f), static_cast<off_t>(log_kept_)) != 0) {
    // the error stands; the reader ends at the last complete event (./asv log export says where)
  }
  log_error_ = err ? err : EIO;
  report_failure(opt_.log_path, "event log", log_error_, log_kept_);
}

void RecorderNode::check_health() {
  if (trace_ && trace_->error() && !trace_reported_) {
    trace_reported_ = true;
    report_failure(opt_.trace_path, "trace", trace_->error(), trace_->bytes_kept());
  }
}

void RecorderNode::report_failure(const std::string& path, const std::string& what, int err, int64_t kept) {
  const std::string text = path + ": cannot write the " + what + ": " + std::strerror(err) + "; it ends at byte " +
                           std::to_string(kept) + " (the last complete " + (what == "trace" ? "row" : "event") +
                           " flushed), recording it stopped; the set walks on";
  publish(
      lcm_, "EVENT",
      make_event(event_t::SEV_ERROR, event_t::KIND_RECORDING, 0, opt_.name, -1, 0.0, text.substr(0, 199), clock_()));
  std::fprintf(stderr, "[%s] ERROR: %s\n", opt_.name.c_str(), text.c_str());
}

}  // namespace asv
