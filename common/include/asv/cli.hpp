// Command-line handling shared by the executables: the common options and CLI11's errors mapped
// to our exit statuses (usage errors: 2).
#pragma once

#include <CLI/CLI.hpp>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "asv/fault_options.hpp"
#include "asv/process.hpp"
#include "asv/version.hpp"

namespace asv {

// --version: the git version of the source and the SHA-256 of the running binary (version.hpp).
inline void add_version_flag(CLI::App& app) {
  app.set_version_flag(
      "--version", [&app] { return version_text(app.get_name()); },
      "print the git version and the binary's SHA-256, then exit");
}

struct CommonOptions {
  std::string lcm_url = kDefaultLcmUrl;
  std::string name;
};

inline void add_common_options(CLI::App& app, CommonOptions& o) {
  app.add_option("--lcm-url", o.lcm_url, "LCM URL (udpm://GROUP:PORT?ttl=0 inside a private namespace)")
      ->capture_default_str();
  app.add_option("--name", o.name, "name in HEARTBEAT and in log lines")->capture_default_str();
  add_version_flag(app);
}

// An integer option in [lo, hi]: the error names the value and what is accepted
// ("--miss-limit: '0': expected an integer 1..1000"). Checked on the text, before CLI11 converts it.
inline CLI::Validator integer_in(long lo, long hi) {
  const std::string accepted = "an integer " + std::to_string(lo) + ".." + std::to_string(hi);
  return CLI::Validator(
      [lo, hi, accepted](std::string& s) -> std::string {
        char* end = nullptr;
        errno = 0;
        const long n = std::strtol(s.c_str(), &end, 10);
        if (s.empty() || !end || *end || errno == ERANGE || n < lo || n > hi)
          return "'" + s + "': expected " + accepted;
        return {};
      },
      "INT in " + std::to_string(lo) + ".." + std::to_string(hi));
}

// The fault options of asv_sim and asv_supervisor (docs/fault_tolerance.md), declared once.
// `miss_help` says what a miss is for the program (asv_supervisor: realtime and lockstep timeouts).
inline void add_fault_options(CLI::App& app, FaultOptions& o,
                              const std::string& miss_help = "a leg is faulty at its N-th consecutive missed state") {
  app.add_option("--miss-limit", o.miss_limit, miss_help)
      ->type_name("N")
      ->check(integer_in(kMinMissLimit, kMaxMissLimit))
      ->capture_default_str();
  app.add_flag("--auto-resume", o.auto_resume,
               "resume walking at once when every faulty leg is ready again (as \"auto_resume\": true)");
  app.add_flag("--no-containment", o.no_containment,
               "TESTS ONLY: detect faults but keep walking (shows the drag of a locked leg)");
}

// Parses; returns -1 to go on, or the exit status (0 for --help and --version, 2 for a usage
// error).
inline int parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    app.exit(e);
    return 0;
  } catch (const CLI::CallForVersion& e) {
    std::fputs((std::string(e.what()) + "\n").c_str(), stdout);
    return 0;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: %s\nRun with --help for the options.\n", app.get_name().c_str(), e.what());
    return 2;
  }
  return -1;
}

}  // namespace asv
