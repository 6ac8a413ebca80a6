// Shared pieces of the kiwi-model subcommands.
#pragma once

#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "kiwi/model/parameters.hpp"

namespace kiwi::tool {

// A command line the user must fix (exit status 2).
class UsageError : public std::runtime_error {
 public:
  explicit UsageError(const std::string& what);
};

// --key value options and --flag flags after the subcommand, parsed by CLI11;
// --params is accepted everywhere.
class Options {
 public:
  Options(int argc, char** argv, int first, const std::set<std::string>& valued,
          const std::set<std::string>& flags);
  [[nodiscard]] bool has(const std::string& key) const;
  [[nodiscard]] std::string text(const std::string& key, const std::string& fallback) const;
  [[nodiscard]] std::string required(const std::string& key) const;
  [[nodiscard]] double number(const std::string& key, double fallback) const;

 private:
  std::map<std::string, std::string> values_;
  std::set<std::string> flags_;
};

double parse_number(const std::string& text, const std::string& what);
kiwi::model::Parameters load(const Options& options);
std::string plot_terminal(const std::string& path);
std::string gnuplot_escape(const std::string& text);
void run_gnuplot(const std::string& script_path, const std::string& script);
void write_text(const std::string& path, const std::string& content);

int cmd_paper(int argc, char** argv);

}  // namespace kiwi::tool
