// Validation as MATLAB's `compare` reports it: per output,
//   fit = 100 (1 − ‖y − ŷ‖ / ‖y − mean(y)‖)  [%]
// on a held-out phase replayed through the identified model.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "kiwi/ident/capture.hpp"
#include "kiwi/ident/identification.hpp"
#include "kiwi/model/parameters.hpp"

namespace kiwi::ident {

double nrmse_fit_percent(const std::vector<double>& measured, const std::vector<double>& predicted);

struct OutputComparison {
  std::string name;  // "wheel_speed_1", "current_1", ...
  std::string unit;
  double fit_percent = 0.0;
  std::vector<double> measured;
  std::vector<double> predicted;
};

struct ValidationResult {
  Phase phase = Phase::validation;
  double period_s = 0.0;
  std::vector<OutputComparison> outputs;  // wheel speeds 1-3, then currents 1-3
  [[nodiscard]] double worst_fit_percent() const;
};

// Throws Refusal if the phase is missing or has no quiet lead-in.
ValidationResult validate(const Capture& capture, Phase phase, const IdentifiedModel& model);

}  // namespace kiwi::ident
