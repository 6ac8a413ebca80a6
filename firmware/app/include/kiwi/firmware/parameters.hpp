// The drive's parameters: a fixed table (generated from protocol.json) of
// values held in thousandths of their unit, exactly as they travel over CAN
// and sit in flash, so range checks are exact integer comparisons.
#pragma once

#include <array>
#include <cstdint>

#include "kiwi/protocol/frames.hpp"
#include "kiwi/protocol/parameter_table.hpp"

namespace kiwi::firmware {

using protocol::kParameterCount;
using protocol::ParameterIndex;
using protocol::ParameterStatus;

class Parameters {
 public:
  using Values = std::array<std::int32_t, kParameterCount>;

  Parameters() { restore_defaults(); }

  void restore_defaults();

  [[nodiscard]] std::int32_t milli(ParameterIndex index) const {
    return values_[static_cast<std::size_t>(index)];
  }
  [[nodiscard]] float value(ParameterIndex index) const { return static_cast<float>(milli(index)) * 0.001F; }
  // Whole units of a non-negative integer parameter.
  [[nodiscard]] std::uint32_t whole(ParameterIndex index) const {
    return static_cast<std::uint32_t>(milli(index) / 1000);
  }
  // A sign parameter: -1 or +1.
  [[nodiscard]] int sign(ParameterIndex index) const { return milli(index) < 0 ? -1 : 1; }

  // Range (and whole-unit) check of one value, without the cross checks.
  [[nodiscard]] static ParameterStatus check(std::uint8_t index, std::int32_t value_milli);
  // Writes one value; refused when out of range or when it would make the set
  // inconsistent (e.g. under-voltage at or above over-voltage).
  ParameterStatus write(std::uint8_t index, std::int32_t value_milli);
  [[nodiscard]] std::int32_t read(std::uint8_t index) const { return values_[index]; }

  [[nodiscard]] const Values& values() const { return values_; }
  // Replaces every value when all are in range and consistent; false leaves the set unchanged.
  bool assign(const Values& values);

  [[nodiscard]] static bool consistent(const Values& values);

 private:
  Values values_{};
};

}  // namespace kiwi::firmware
