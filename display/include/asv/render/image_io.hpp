// Writing frames: PNG files (libpng; optionally atomically: temporary file + rename), and an MP4
// through an ffmpeg child process fed raw RGBA frames on a pipe (H.264, yuv420p).
// Images passed here are top-down RGBA (row 0 = top).
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <string>
#include <vector>

namespace asv::render {

// Throws std::runtime_error naming the path when it cannot be written.
void write_png(const std::string& path, const uint8_t* rgba_top_down, int w, int h, int compression = 3);
// Writes path + ".tmp<pid>" then renames it over `path`, so a reader never sees half a file.
void write_png_atomic(const std::string& path, const uint8_t* rgba_top_down, int w, int h, int compression = 3);
// Reads an 8-bit RGB/RGBA PNG into top-down RGBA (tests, golden images).
bool read_png(const std::string& path, std::vector<uint8_t>& rgba, int& w, int& h);

// Checks that a file can be created at `path` (creates and removes it if it did not exist);
// returns an empty string or the reason.
std::string check_writable_file(const std::string& path);
// Creates the directory (and parents) if needed and checks that files can be written in it.
std::string ensure_writable_dir(const std::string& dir);

class FfmpegWriter {
 public:
  // Starts `ffmpeg` writing `path`; throws std::runtime_error when it cannot be started.
  FfmpegWriter(const std::string& path, int w, int h, double fps, const std::string& preset = "veryfast", int crf = 20);
  ~FfmpegWriter();
  FfmpegWriter(const FfmpegWriter&) = delete;
  FfmpegWriter& operator=(const FfmpegWriter&) = delete;
  void write(const uint8_t* rgba_top_down);  // throws when ffmpeg has gone away
  // Closes the pipe and waits; returns ffmpeg's exit status (0 = ok).
  int close();
  int64_t frames() const { return frames_; }

 private:
  std::string path_;
  int w_, h_;
  int fd_ = -1;
  pid_t pid_ = -1;
  int64_t frames_ = 0;
};

}  // namespace asv::render
