// Command-line handling shared by the executables: the common options and CLI11's errors mapped
// to our exit statuses (usage errors: 2).
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "asv/process.hpp"

namespace asv {

struct CommonOptions {
  std::string lcm_url = kDefaultLcmUrl;
  std::string name;
};

inline void add_common_options(CLI::App& app, CommonOptions& o) {
  app.add_option("--lcm-url", o.lcm_url, "LCM URL (udpm://GROUP:PORT?ttl=0 inside a private namespace)")
      ->capture_default_str();
  app.add_option("--name", o.name, "name in HEARTBEAT and in log lines")->capture_default_str();
}

// Parses; returns -1 to go on, or the exit status (0 for --help, 2 for a usage error).
inline int parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    app.exit(e);
    return 0;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: %s\nRun with --help for the options.\n", app.get_name().c_str(), e.what());
    return 2;
  }
  return -1;
}

}  // namespace asv
