// The fixed-point controller behind the drive application's float interface:
// converts the application's inputs to the controller's Q formats and its
// outputs back. The conversions run outside the controller's integer halves
// (checked for floating point by tick_disassembly_check.py) and round the same
// way on every platform.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

#include "kiwi/control/drive_controller.hpp"
#include "kiwi/control/fixed_point_controller.hpp"
#include "kiwi/hal/timing.hpp"

namespace kiwi::closed_loop {

// The controller's integer halves as functions of their own, so that their
// disassembly can be checked for floating point (tick_disassembly_check.py)
// and their instructions counted without the float conversions around them.
[[gnu::noinline]] inline void fixed_point_observe(control::FixedPointDriveController& controller,
                                                  const control::FixedControlInput& in) {
  controller.observe(in);
}
[[gnu::noinline]] inline control::FixedControlOutput fixed_point_control(
    control::FixedPointDriveController& controller) {
  return controller.control();
}

// Scaling by a power of two is exact in float and commutes with rounding, so
// these give the same result as exact arithmetic rounded once, on every
// platform, without double (soft-float double on the M3 costs far more).
inline std::int32_t to_q(float value, int fraction_bits) {
  const float scaled = std::ldexp(value, fraction_bits);
  if (!(scaled < 2147483648.0F)) {
    return scaled > 0.0F ? INT32_MAX : 0;  // NaN -> 0
  }
  if (scaled < -2147483648.0F) {
    return INT32_MIN;
  }
  return static_cast<std::int32_t>(std::lround(scaled));
}

inline float from_q(std::int32_t raw, int fraction_bits) {
  return std::ldexp(static_cast<float>(raw), -fraction_bits);
}

class FixedPointFirmwareController {
 public:
  using Input = control::ControlInput<float>;
  using Output = control::ControlOutput<float>;

  explicit FixedPointFirmwareController(const control::FixedGains& gains)
      : controller_(gains), format_(gains.format) {}

  void reset() { controller_.reset(); }

  void set_twist_command(const Eigen::Vector3f& twist) {
    controller_.set_twist_command({to_q(twist(0), format_.twist_bits), to_q(twist(1), format_.twist_bits),
                                   to_q(twist(2), format_.twist_bits)});
  }

  Output step(const Input& in) {
    observe(in);
    return control();
  }

  // The two halves of the tick (as in the controller): inputs to Q formats and
  // the integer observer; the integer control law and its outputs back to float.
  void observe(const Input& in) {
    control::FixedControlInput fixed_in;
    for (int k = 0; k < 3; ++k) {
      const auto i = static_cast<std::size_t>(k);
      fixed_in.wheel_angle_increment[i] = to_q(in.wheel_angle_increment_rad(k), format_.angle_bits);
      fixed_in.motor_current[i] = to_q(in.motor_current_a(k), format_.current_bits);
    }
    fixed_in.currents_valid = in.currents_valid;
    fixed_in.bus_voltage = to_q(in.bus_voltage_v, format_.voltage_bits);
    const std::uint32_t start = read_clock();
    fixed_point_observe(controller_, fixed_in);
    last_observe_core_ = read_clock() - start;
  }

  Output control() {
    const std::uint32_t start = read_clock();
    const control::FixedControlOutput fixed_out = fixed_point_control(controller_);
    last_control_core_ = read_clock() - start;
    Output out;
    for (int k = 0; k < 3; ++k) {
      const auto i = static_cast<std::size_t>(k);
      out.voltage_v(k) = from_q(fixed_out.voltage[i], format_.voltage_bits);
      out.estimated_wheel_speed_rad_s(k) = from_q(fixed_out.estimated_wheel_speed[i], format_.speed_bits);
      out.estimated_current_a(k) = from_q(fixed_out.estimated_current[i], format_.current_bits);
      out.angle_innovation_rad(k) = from_q(fixed_out.angle_innovation[i], format_.angle_bits);
    }
    out.voltage_saturated = fixed_out.voltage_saturated;
    return out;
  }

  // Counts the integer halves on this clock (the target's instruction counter):
  // four clock reads per tick, which the caller subtracts.
  void measure_with(const hal::MonotonicClock& clock) { clock_ = &clock; }
  [[nodiscard]] std::uint32_t last_observe_core() const { return last_observe_core_; }
  [[nodiscard]] std::uint32_t last_control_core() const { return last_control_core_; }
  static constexpr std::uint32_t kClockReadsPerStep = 4;

 private:
  [[nodiscard]] std::uint32_t read_clock() const { return clock_ != nullptr ? clock_->cycle_count() : 0U; }

  control::FixedPointDriveController controller_;
  control::FixedFormat format_;
  const hal::MonotonicClock* clock_ = nullptr;
  std::uint32_t last_observe_core_ = 0;
  std::uint32_t last_control_core_ = 0;
};

}  // namespace kiwi::closed_loop
