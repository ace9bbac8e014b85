#include "asv/version.hpp"

#include <openssl/evp.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <vector>

#include "asv_version.hpp"  // generated at build time (cmake/write_version.cmake)

namespace asv {

const char* git_version() { return ASV_GIT_VERSION; }

namespace {
std::string self_path() {
  std::vector<char> buf(4096);
  const ssize_t n = ::readlink("/proc/self/exe", buf.data(), buf.size() - 1);
  return n > 0 ? std::string(buf.data(), static_cast<std::size_t>(n)) : std::string("/proc/self/exe");
}
}  // namespace

std::string binary_sha256() {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen("/proc/self/exe", "rb"), &std::fclose);
  if (!f) throw std::runtime_error(self_path() + ": cannot read the binary: " + std::strerror(errno));
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> ctx(EVP_MD_CTX_new(), &EVP_MD_CTX_free);
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1) throw std::runtime_error("SHA-256 unavailable");
  std::vector<unsigned char> buf(1 << 16);
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), f.get())) > 0) EVP_DigestUpdate(ctx.get(), buf.data(), n);
  if (std::ferror(f.get())) throw std::runtime_error(self_path() + ": error reading the binary");
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx.get(), md, &len);
  std::string hex;
  char two[3];
  for (unsigned int i = 0; i < len; ++i) {
    std::snprintf(two, sizeof two, "%02x", md[i]);
    hex += two;
  }
  return hex;
}

std::string version_text(const std::string& program) {
  std::string sha;
  try {
    sha = binary_sha256();
  } catch (const std::exception& e) {
    sha = std::string("unavailable (") + e.what() + ")";
  }
  return program + " " + git_version() + "\nsha256 " + sha + "  " + self_path();
}

}  // namespace asv
