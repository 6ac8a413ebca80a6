#include "kiwi/ident/validation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "kiwi/ident/fit.hpp"
#include "kiwi/ident/model_simulator.hpp"

namespace kiwi::ident {

double nrmse_fit_percent(const std::vector<double>& measured, const std::vector<double>& predicted) {
  double mean = 0.0;
  for (double y : measured) {
    mean += y;
  }
  mean /= static_cast<double>(measured.empty() ? 1 : measured.size());
  double error2 = 0.0;
  double spread2 = 0.0;
  for (std::size_t k = 0; k < measured.size(); ++k) {
    error2 += (measured[k] - predicted[k]) * (measured[k] - predicted[k]);
    spread2 += (measured[k] - mean) * (measured[k] - mean);
  }
  if (!(spread2 > 0.0)) {
    return -std::numeric_limits<double>::infinity();  // a constant output cannot validate anything
  }
  return 100.0 * (1.0 - std::sqrt(error2) / std::sqrt(spread2));
}

double ValidationResult::worst_fit_percent() const {
  double worst = std::numeric_limits<double>::infinity();
  for (const auto& o : outputs) {
    worst = std::min(worst, o.fit_percent);
  }
  return worst;
}

ValidationResult validate(const Capture& capture, Phase phase, const IdentifiedModel& model) {
  const std::vector<CaptureSample> samples = capture.phase(phase);
  if (samples.empty()) {
    throw Refusal(std::string("the capture has no ") + phase_name(phase) + " phase to validate on");
  }
  const std::array<double, 3> offsets = quiet_offsets(samples, phase_name(phase));
  ValidationResult result;
  result.phase = phase;
  result.period_s = samples.front().period_s;
  std::vector<std::array<double, 3>> voltages;
  voltages.reserve(samples.size());
  for (const auto& s : samples) {
    voltages.push_back(s.voltage_v);
  }
  const bool bodyless = phase == Phase::electrical || phase == Phase::blocks;
  const Prediction prediction = predict(model, voltages, result.period_s, bodyless);
  const double counts_per_rad =
      model.parameters.encoder_counts_per_wheel_rev() / (2.0 * 3.14159265358979323846);
  for (std::size_t w = 0; w < 3; ++w) {
    OutputComparison speed{"wheel_speed_" + std::to_string(w + 1), "rad/s", 0.0, {}, {}};
    OutputComparison current{"current_" + std::to_string(w + 1), "A", 0.0, {}, {}};
    for (std::size_t k = 1; k < samples.size(); ++k) {
      speed.measured.push_back(static_cast<double>(samples[k].encoder_increment[w]) / counts_per_rad /
                               result.period_s);
      speed.predicted.push_back(prediction.mean_speed_rad_s[k][w]);
      current.measured.push_back(samples[k].current_a[w] - offsets[w]);
      current.predicted.push_back(prediction.current_a[k][w]);
    }
    speed.fit_percent = nrmse_fit_percent(speed.measured, speed.predicted);
    current.fit_percent = nrmse_fit_percent(current.measured, current.predicted);
    result.outputs.push_back(std::move(speed));
    result.outputs.push_back(std::move(current));
  }
  // Speeds first, then currents, as the report lists them.
  std::stable_partition(result.outputs.begin(), result.outputs.end(),
                        [](const OutputComparison& o) { return o.unit == "rad/s"; });
  return result;
}

}  // namespace kiwi::ident
