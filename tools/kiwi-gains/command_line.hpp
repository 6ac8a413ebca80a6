// The host tools' command-line convention over CLI11 (kiwi-gains, kiwi-sim,
// kiwi-plant, kiwi-ctl, kiwi-model include this from here): --help prints the
// help on stdout and exits 0; a usage error goes to the tool's usage(), which
// prints the problem and the usage on stderr and exits 2.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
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

}  // namespace kiwi::tools
