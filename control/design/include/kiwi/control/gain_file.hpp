// Gain sets on the host: a text gain file (run-time loading) and the C++
// header the firmware compiles in (generated at build time by kiwi-gains).
#pragma once

#include <stdexcept>
#include <string>

#include "kiwi/control/drive_gains.hpp"
#include "kiwi/control/fixed_point_controller.hpp"

namespace kiwi::control {

// A gain file the user must fix; what() reads "FILE:LINE: reason".
class GainFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One field per line, "name value value ..." (matrices row-major), '#' comments.
std::string format_gain_file(const ControllerGains<double>& gains, const std::string& comment);
ControllerGains<double> parse_gain_file(const std::string& text, const std::string& name_for_messages);
ControllerGains<double> load_gain_file(const std::string& path);

// Header with `inline constexpr` arrays for one gain set: the packed float
// gains (unpack_controller_gains<float>) and the fixed-point FixedGains
// aggregate, in namespace kiwi::control::gains::<identifier>.
std::string generate_gain_header(const std::string& identifier, const std::string& source_description,
                                 const ControllerGains<double>& gains, const FixedGains& fixed_gains);

}  // namespace kiwi::control
