// "--name value" and "--flag" arguments of the host tools (kiwi-gains,
// kiwi-sim; kiwi-sim includes this from here). A missing value or an unknown
// option goes to the tool's usage(), which exits.
#pragma once

#include <cstdlib>
#include <string>
#include <vector>

namespace kiwi::tools {

class CommandLine {
 public:
  using Usage = void (*)(const std::string& why);  // prints and exits

  CommandLine(int argc, char** argv, Usage usage) : args_(argv + 1, argv + argc), usage_(usage) {}

  // Moves to the next argument; false after the last.
  bool next() {
    if (at_ >= args_.size()) {
      return false;
    }
    option_ = args_[at_++];
    return true;
  }
  [[nodiscard]] const std::string& option() const { return option_; }

  // The argument after the option.
  std::string value() {
    if (at_ >= args_.size()) {
      fail(option_ + " needs a value");
    }
    return args_[at_++];
  }
  double number() { return std::atof(value().c_str()); }

  [[noreturn]] void unknown() { fail("unknown option " + option_); }

 private:
  [[noreturn]] void fail(const std::string& why) {
    usage_(why);
    std::exit(2);  // usage() exits already; keeps this [[noreturn]] for any Usage
  }

  std::vector<std::string> args_;
  std::size_t at_ = 0;
  std::string option_;
  Usage usage_;
};

}  // namespace kiwi::tools
