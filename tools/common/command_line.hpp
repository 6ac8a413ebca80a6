// The host tools' command-line convention over CLI11: --help prints the help
// on stdout and exits 0; a usage error goes to the tool's usage(), which prints
// the problem and the usage on stderr and exits 2; anything a tool's run throws
// ends it with the error's message and the tool's error status.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

namespace kiwi::tools {

using Usage = void (*)(const std::string& why);  // prints and exits

// An option given twice takes its last value, as the tools always did.
inline void take_last_values(CLI::App& app) {
  for (CLI::Option* option : app.get_options()) {
    option->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  }
}

inline void parse_or_exit(CLI::App& app, int argc, char** argv, Usage usage) {
  take_last_values(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::fputs(app.help().c_str(), stdout);
    std::exit(0);
  } catch (const CLI::ParseError& error) {
    usage(error.what());
    std::exit(2);  // usage() exits already
  }
}

// A tool's main: no exception escapes it (clang-tidy bugprone-exception-escape),
// and the user reads what went wrong instead of a terminate().
inline int run_reporting_errors(const char* tool, int (*run)(int, char**), int argc, char** argv,
                                int error_status) noexcept {
  try {
    return run(argc, argv);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "%s: %s\n", tool, error.what());
  } catch (...) {
    std::fprintf(stderr, "%s: unexpected error\n", tool);
  }
  return error_status;
}

}  // namespace kiwi::tools
