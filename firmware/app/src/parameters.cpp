#include "kiwi/firmware/parameters.hpp"

namespace kiwi::firmware {

void Parameters::restore_defaults() {
  for (std::size_t i = 0; i < kParameterCount; ++i) {
    values_[i] = protocol::kParameterSpecs[i].default_milli;
  }
}

ParameterStatus Parameters::check(std::uint8_t index, std::int32_t value_milli) {
  if (index >= kParameterCount) {
    return ParameterStatus::unknown_index;
  }
  const auto& spec = protocol::kParameterSpecs[index];
  if (value_milli < spec.min_milli || value_milli > spec.max_milli) {
    return ParameterStatus::out_of_range;
  }
  if (spec.integer && value_milli % 1000 != 0) {
    return ParameterStatus::out_of_range;
  }
  if (spec.sign && value_milli != 1000 && value_milli != -1000) {
    return ParameterStatus::out_of_range;
  }
  return ParameterStatus::ok;
}

bool Parameters::consistent(const Values& values) {
  const auto at = [&](ParameterIndex index) { return values[static_cast<std::size_t>(index)]; };
  return at(ParameterIndex::bus_under_voltage_v) < at(ParameterIndex::bus_over_voltage_v);
}

ParameterStatus Parameters::write(std::uint8_t index, std::int32_t value_milli) {
  const ParameterStatus status = check(index, value_milli);
  if (status != ParameterStatus::ok) {
    return status;
  }
  Values candidate = values_;
  candidate[index] = value_milli;
  if (!consistent(candidate)) {
    return ParameterStatus::inconsistent;
  }
  values_ = candidate;
  return ParameterStatus::ok;
}

bool Parameters::assign(const Values& values) {
  for (std::size_t i = 0; i < kParameterCount; ++i) {
    if (check(static_cast<std::uint8_t>(i), values[i]) != ParameterStatus::ok) {
      return false;
    }
  }
  if (!consistent(values)) {
    return false;
  }
  values_ = values;
  return true;
}

}  // namespace kiwi::firmware
