// The fixed-point controller behind the floating-point interface of the other
// controllers (ControlInput/ControlOutput in SI units): inputs into the
// controller's Q formats, outputs back. The one float<->Q boundary: the
// Cortex-M3 image runs it in float, the host's scenarios in double.
#pragma once

#include <Eigen/Core>
#include <array>
#include <bit>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "kiwi/control/drive_controller.hpp"
#include "kiwi/control/fixed_point_controller.hpp"

namespace kiwi::control {

namespace fixed {

// 2^n exactly, from its bit pattern (|n| well inside the normal exponents,
// as every Q format's fraction bits are): x·2^n is what ldexp(x, n) returns,
// without its library call (two on a soft-float M3).
template <std::floating_point Scalar>
Scalar power_of_two(int n) {
  static_assert(sizeof(Scalar) == 4 || sizeof(Scalar) == 8, "IEEE single or double");
  if constexpr (sizeof(Scalar) == 4) {
    return std::bit_cast<Scalar>(static_cast<std::uint32_t>(127 + n) << 23U);
  } else {
    return std::bit_cast<Scalar>(static_cast<std::uint64_t>(1023 + n) << 52U);
  }
}

// to_q and from_q for float in integer arithmetic on the value's bits: on a
// core without an FPU the float compares, rounding and conversions they
// replace are library calls. The same results as the arithmetic below, for
// every float (host_tests: FixedPointAdapter).
[[gnu::always_inline]] inline std::int32_t float_to_q(float value, int fraction_bits) {
  const auto bits = std::bit_cast<std::uint32_t>(value);
  const bool negative = (bits >> 31U) != 0U;
  const auto biased = static_cast<int>((bits >> 23U) & 0xFFU);
  std::uint32_t mantissa = bits & 0x7FFFFFU;
  if (biased == 0xFF) {  // ±inf saturates, NaN gives 0
    return mantissa != 0U ? 0 : (negative ? INT32_MIN : INT32_MAX);
  }
  int exponent = -149;  // |value| = mantissa · 2^exponent (subnormal: biased 0)
  if (biased != 0) {
    mantissa |= 0x800000U;
    exponent = biased - 150;
  }
  const int shift = exponent + fraction_bits;  // |value · 2^fraction_bits| = mantissa · 2^shift
  std::uint64_t magnitude = 0;                 // rounded half away from zero
  if (shift >= 0) {
    magnitude =
        shift > 31 ? std::uint64_t{1} << 32U : std::uint64_t{mantissa} << static_cast<unsigned>(shift);
  } else if (shift >= -24) {  // mantissa < 2^24: from 2^-25 on, below one half
    const auto right = static_cast<unsigned>(-shift);
    magnitude = (std::uint64_t{mantissa} + (std::uint64_t{1} << (right - 1U))) >> right;
  }
  if (magnitude >= (std::uint64_t{1} << 31U)) {
    return negative ? INT32_MIN : INT32_MAX;
  }
  const auto q = static_cast<std::int32_t>(magnitude);
  return negative ? -q : q;
}

[[gnu::always_inline]] inline float float_from_q(std::int32_t raw, int fraction_bits) {
  if (raw == 0) {
    return 0.0F;
  }
  const bool negative = raw < 0;
  const std::uint32_t magnitude =
      negative ? 0U - static_cast<std::uint32_t>(raw) : static_cast<std::uint32_t>(raw);
  int top = 31 - std::countl_zero(magnitude);  // magnitude in [2^top, 2^(top+1))
  std::uint32_t mantissa = 0;                  // 24 bits, to nearest, ties to even
  if (top > 23) {
    const auto drop = static_cast<unsigned>(top - 23);
    const std::uint32_t rest = magnitude & ((1U << drop) - 1U);
    const std::uint32_t half = 1U << (drop - 1U);
    mantissa = magnitude >> drop;
    if (rest > half || (rest == half && (mantissa & 1U) != 0U)) {
      ++mantissa;
    }
    if (mantissa == (1U << 24U)) {
      mantissa >>= 1U;
      ++top;
    }
  } else {
    mantissa = magnitude << static_cast<unsigned>(23 - top);
  }
  const auto biased = static_cast<std::uint32_t>(top + 127 - fraction_bits);
  return std::bit_cast<float>((negative ? 0x80000000U : 0U) | (biased << 23U) | (mantissa & 0x7FFFFFU));
}

// Scaling by a power of two is exact and commutes with rounding, so these give
// exact arithmetic rounded once (to nearest, ties away), on every platform,
// and need no double on a float target (soft-float double on the M3 costs far
// more). Out of range saturates; NaN gives 0.
template <std::floating_point Scalar>
[[gnu::always_inline]] inline std::int32_t to_q(Scalar value, int fraction_bits) {
  if constexpr (std::is_same_v<Scalar, float>) {
    return float_to_q(value, fraction_bits);
  } else {
    const Scalar scaled = value * power_of_two<Scalar>(fraction_bits);
    // 2^31 - 0.5 and -2^31 - 0.5 rounded to Scalar: the values whose nearest integer leaves int32.
    if (!(scaled < static_cast<Scalar>(2147483647.5))) {
      return scaled > Scalar(0) ? INT32_MAX : 0;
    }
    if (scaled <= static_cast<Scalar>(-2147483648.5)) {
      return INT32_MIN;
    }
    return static_cast<std::int32_t>(std::lround(scaled));
  }
}

template <std::floating_point Scalar>
[[gnu::always_inline]] inline Scalar from_q(std::int32_t raw, int fraction_bits) {
  if constexpr (std::is_same_v<Scalar, float>) {
    return float_from_q(raw, fraction_bits);
  } else {
    return static_cast<Scalar>(raw) * power_of_two<Scalar>(-fraction_bits);
  }
}

template <std::floating_point Scalar>
[[gnu::always_inline]] inline FixedVector to_q(const Eigen::Matrix<Scalar, 3, 1>& value, int fraction_bits) {
  return {to_q(value(0), fraction_bits), to_q(value(1), fraction_bits), to_q(value(2), fraction_bits)};
}

template <std::floating_point Scalar>
[[gnu::always_inline]] inline Eigen::Matrix<Scalar, 3, 1> from_q(const FixedVector& raw, int fraction_bits) {
  return {from_q<Scalar>(raw[0], fraction_bits), from_q<Scalar>(raw[1], fraction_bits),
          from_q<Scalar>(raw[2], fraction_bits)};
}

// A positive finite factor as a FixedScalar into out_bits, holding a normal
// float's 24 bits exactly: y = x·value >> shift is x·factor in out_bits,
// rounded once. value lies in [2^26, 2^27); for a factor too coarse for a
// shift (factor·2^out_bits ≥ 2^26, an integer then) it is that integer,
// saturated; for one so fine that an int16 count rounds to 0 either way,
// the shift stops at 62. Made where the configuration is, not in the tick.
inline FixedScalar scalar_to_q(float factor, int out_bits) {
  const auto biased = static_cast<int>((std::bit_cast<std::uint32_t>(factor) >> 23U) & 0xFFU);
  const int fitting = 26 - (biased - 127) - out_bits;
  const int shift = fitting < 0 ? 0 : (fitting > 62 ? 62 : fitting);
  return {float_to_q(factor, out_bits + shift), static_cast<std::int8_t>(shift)};
}

}  // namespace fixed

// The Input of a controller that takes the encoder increments as counted
// (TakesEncoderCounts): the adapter scales them into its angle format.
template <std::floating_point Scalar>
struct CountedControlInput {
  std::array<std::int16_t, 3> wheel_increment_counts{};  // since the last tick
  Eigen::Matrix<Scalar, 3, 1> motor_current_a;
  bool currents_valid = false;
  Scalar bus_voltage_v{};
};

enum class EncoderIncrements { radians, counts };

// The increments as `In` carries them; `per_count` scales counts.
template <typename In>
FixedControlInput to_fixed_input(const FixedFormat& f, const In& in, const fixed::FixedScalar& per_count) {
  FixedControlInput out;
  if constexpr (requires { in.wheel_increment_counts; }) {
    for (std::size_t w = 0; w < 3; ++w) {
      out.wheel_angle_increment[w] = per_count.apply(in.wheel_increment_counts[w]);
    }
  } else {
    out.wheel_angle_increment = fixed::to_q(in.wheel_angle_increment_rad, f.angle_bits);
  }
  out.motor_current = fixed::to_q(in.motor_current_a, f.current_bits);
  out.currents_valid = in.currents_valid;
  out.bus_voltage = fixed::to_q(in.bus_voltage_v, f.voltage_bits);
  return out;
}
template <std::floating_point Scalar>
FixedControlInput to_fixed_input(const FixedFormat& f, const ControlInput<Scalar>& in) {
  return to_fixed_input(f, in, fixed::FixedScalar{});
}

template <std::floating_point Scalar>
ControlOutput<Scalar> from_fixed_output(const FixedFormat& f, const FixedControlOutput& in) {
  ControlOutput<Scalar> out;
  out.voltage_v = fixed::from_q<Scalar>(in.voltage, f.voltage_bits);
  out.estimated_wheel_speed_rad_s = fixed::from_q<Scalar>(in.estimated_wheel_speed, f.speed_bits);
  out.estimated_current_a = fixed::from_q<Scalar>(in.estimated_current, f.current_bits);
  out.angle_innovation_rad = fixed::from_q<Scalar>(in.angle_innovation, f.angle_bits);
  out.voltage_saturated = in.voltage_saturated;
  return out;
}

// The adapter. Core is the integer controller, or a wrapper of it with the
// same members (the emulated M3 image counts the instructions of its halves).
// With EncoderIncrements::counts its Input carries the increments as counted,
// scaled by what set_radians_per_count was given (the drive's parameter set).
template <std::floating_point Scalar, typename Core = FixedPointDriveController,
          EncoderIncrements kIncrements = EncoderIncrements::radians>
class FixedPointAdapter {
 public:
  using Vector = Eigen::Matrix<Scalar, 3, 1>;
  using Input = std::conditional_t<kIncrements == EncoderIncrements::counts, CountedControlInput<Scalar>,
                                   ControlInput<Scalar>>;
  using Output = ControlOutput<Scalar>;
  // Every output is an int32 in a Q format, converted: never NaN or ±inf.
  static constexpr bool kOutputsAlwaysFinite = true;

  explicit FixedPointAdapter(const FixedGains& gains) : core_(gains) {}
  // A core whose gains are built into the image (BuiltInFixedGains).
  FixedPointAdapter() = default;

  void reset() { core_.reset(); }
  void set_twist_command(const Vector& twist) {
    core_.set_twist_command(fixed::to_q(twist, format().twist_bits));
  }

  Output step(const Input& in) {
    observe(in);
    return control();
  }
  // The two halves of the tick, as in the controller.
  void observe(const Input& in) { core_.observe(to_fixed_input(format(), in, angle_per_count_)); }

  // The encoder's scale for counted increments: the design's
  // (FixedGains::radians_per_count) until the drive tick sets its
  // configuration's, when it is built (the parameter set in flash may count
  // otherwise than the file the gains were designed from).
  void set_radians_per_count(float radians_per_count) requires(kIncrements == EncoderIncrements::counts) {
    angle_per_count_ = radians_per_count > 0.0F ? fixed::scalar_to_q(radians_per_count, format().angle_bits)
                                                : fixed::FixedScalar{};
  }
  Output control() { return from_fixed_output<Scalar>(format(), core_.control()); }

  [[nodiscard]] Core& core() { return core_; }
  [[nodiscard]] const Core& core() const { return core_; }
  // The core's: a constant for gains built into the image.
  [[nodiscard]] const FixedFormat& format() const { return core_.gains().format; }

 private:
  Core core_;
  fixed::FixedScalar angle_per_count_ = core_.gains().radians_per_count;  // angle_bits ← one count
};

}  // namespace kiwi::control
