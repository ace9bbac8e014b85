// The trace's flush policy and its full disk (docs/reliability.md "Recordings that survive").
#include <stdio_ext.h>  // __fpurge (glibc)
#include <unistd.h>

#include <cerrno>
#include <cstdio>

#include "asv/trace_writer.hpp"

namespace asv {

void TraceWriter::flush() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    flush_ = true;
  }
  wake_.notify_one();
}

void TraceWriter::sync_to_disk() {
  if (error_.load()) return;
  if (std::fflush(f_) == 0 && !std::ferror(f_)) {
    kept_.store(static_cast<int64_t>(::ftello(f_)));
    return;
  }
  // the disk is full (or failing): whatever of the buffer reached the file may end inside a row;
  // drop the rest of the buffer and cut the file back to the end of the last row that was flushed
  const int err = errno ? errno : EIO;
  __fpurge(f_);
  if (::ftruncate(::fileno(f_), static_cast<off_t>(kept_.load())) != 0) {
    // nothing more can be done for the file; the error stands
  }
  error_.store(err);
}

}  // namespace asv
