#include "asv/render/image_io.hpp"

#include <fcntl.h>
#include <png.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace asv::render {

namespace {
struct PngWriteCtx {
  png_structp png = nullptr;
  png_infop info = nullptr;
  ~PngWriteCtx() { png_destroy_write_struct(&png, &info); }
};
}  // namespace

void write_png(const std::string& path, const uint8_t* rgba, int w, int h, int compression) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error(path + ": cannot write: " + std::strerror(errno));
  PngWriteCtx c;
  c.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  c.info = c.png ? png_create_info_struct(c.png) : nullptr;
  if (!c.info) {
    std::fclose(f);
    throw std::runtime_error(path + ": libpng failed to start");
  }
  if (setjmp(png_jmpbuf(c.png))) {
    std::fclose(f);
    throw std::runtime_error(path + ": PNG write failed");
  }
  png_init_io(c.png, f);
  png_set_compression_level(c.png, compression);
  png_set_filter(c.png, 0, PNG_FILTER_SUB);
  // the frames are opaque: store RGB (smaller, faster)
  png_set_IHDR(c.png, c.info, w, h, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(c.png, c.info);
  png_set_filler(c.png, 0, PNG_FILLER_AFTER);  // input rows are RGBA: drop the 4th byte
  for (int y = 0; y < h; ++y) png_write_row(c.png, const_cast<png_bytep>(rgba + size_t(y) * w * 4));
  png_write_end(c.png, nullptr);
  const bool bad = std::fflush(f) != 0 || std::ferror(f);
  if (std::fclose(f) != 0 || bad) throw std::runtime_error(path + ": write error: " + std::strerror(errno));
}

void write_png_atomic(const std::string& path, const uint8_t* rgba, int w, int h, int compression) {
  const std::string tmp = path + ".tmp" + std::to_string(::getpid());
  try {
    write_png(tmp, rgba, w, h, compression);
  } catch (...) {
    ::unlink(tmp.c_str());
    throw;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": cannot replace: " + std::strerror(e));
  }
}

bool read_png(const std::string& path, std::vector<uint8_t>& out, int& w, int& h) {
  png_image img;
  std::memset(&img, 0, sizeof img);
  img.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&img, path.c_str())) return false;
  img.format = PNG_FORMAT_RGBA;
  w = int(img.width);
  h = int(img.height);
  out.resize(PNG_IMAGE_SIZE(img));
  if (!png_image_finish_read(&img, nullptr, out.data(), 0, nullptr)) {
    png_image_free(&img);
    return false;
  }
  return true;
}

std::string check_writable_file(const std::string& path) {
  struct stat st {};
  const bool existed = ::stat(path.c_str(), &st) == 0;
  if (existed && S_ISDIR(st.st_mode)) return "is a directory";
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT, 0644);
  if (fd < 0) return std::strerror(errno);
  ::close(fd);
  if (!existed) ::unlink(path.c_str());
  return "";
}

std::string ensure_writable_dir(const std::string& dir) {
  if (dir.empty()) return "empty path";
  // mkdir -p
  std::string cur;
  for (size_t i = 0; i <= dir.size(); ++i) {
    if (i == dir.size() || dir[i] == '/') {
      if (!cur.empty() && ::mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST) return std::strerror(errno);
    }
    if (i < dir.size()) cur += dir[i];
  }
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0) return std::strerror(errno);
  if (!S_ISDIR(st.st_mode)) return "not a directory";
  if (::access(dir.c_str(), W_OK | X_OK) != 0) return std::strerror(errno);
  return "";
}

FfmpegWriter::FfmpegWriter(const std::string& path, int w, int h, double fps, const std::string& preset, int crf)
    : path_(path), w_(w), h_(h) {
  int p[2];
  if (::pipe2(p, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  char size[32], rate[32], crfs[16];
  std::snprintf(size, sizeof size, "%dx%d", w, h);
  std::snprintf(rate, sizeof rate, "%.6g", fps);
  std::snprintf(crfs, sizeof crfs, "%d", crf);
  // the executable may be chosen with ASV_FFMPEG (tests)
  const char* exe = std::getenv("ASV_FFMPEG");
  if (!exe || !*exe) exe = "ffmpeg";
  int err[2];
  if (::pipe2(err, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  pid_ = ::fork();
  if (pid_ < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid_ == 0) {
    ::dup2(p[0], 0);
    ::setpgid(0, 0);  // Ctrl-C goes to the display, which then closes the pipe and lets ffmpeg finish
    const char* argv[] = {exe,          "-hide_banner", "-loglevel",    "error",      "-nostdin", "-y",
                          "-f",         "rawvideo",     "-pix_fmt",     "rgba",       "-s",       size,
                          "-framerate", rate,           "-i",           "pipe:0",     "-an",      "-c:v",
                          "libx264",    "-preset",      preset.c_str(), "-crf",       crfs,       "-pix_fmt",
                          "yuv420p",    "-movflags",    "+faststart",   path.c_str(), nullptr};
    // -nostdin would stop ffmpeg reading the terminal; the video comes from pipe:0 regardless
    ::execvp(exe, const_cast<char* const*>(argv));
    const int e = errno;
    (void)!::write(err[1], &e, sizeof e);
    ::_exit(127);
  }
  ::close(p[0]);
  ::close(err[1]);
  int e = 0;
  const ssize_t n = ::read(err[0], &e, sizeof e);
  ::close(err[0]);
  if (n == sizeof e) {
    ::close(p[1]);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
    throw std::runtime_error(std::string("cannot start ") + exe + ": " + std::strerror(e) +
                             " (install Debian's ffmpeg: ./asv build does)");
  }
  fd_ = p[1];
  ::signal(SIGPIPE, SIG_IGN);
}

FfmpegWriter::~FfmpegWriter() {
  if (fd_ >= 0 || pid_ > 0) close();
}

void FfmpegWriter::write(const uint8_t* rgba) {
  if (fd_ < 0) throw std::runtime_error(path_ + ": ffmpeg is not running");
  const size_t total = size_t(w_) * h_ * 4;
  size_t done = 0;
  while (done < total) {
    const ssize_t n = ::write(fd_, rgba + done, total - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(path_ + ": ffmpeg stopped reading frames (" + std::strerror(errno) + ")");
    }
    done += size_t(n);
  }
  ++frames_;
}

int FfmpegWriter::close() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  int status = 0;
  if (pid_ > 0) {
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  }
  return 0;
}

}  // namespace asv::render
