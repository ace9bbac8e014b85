// What a binary says about itself (--version, the run metadata): the git version of the source
// tree it was built from and the SHA-256 of the executable file.
#pragma once

#include <string>

namespace asv {

// `git describe --always --dirty --abbrev=12` at build time ("unknown" outside a git checkout).
const char* git_version();
// SHA-256 (hex) of the running executable, read through /proc/self/exe; throws std::runtime_error
// naming the file when it cannot be read.
std::string binary_sha256();
// The text of --version: "PROGRAM VERSION\nsha256 HEX  PATH".
std::string version_text(const std::string& program);

}  // namespace asv
