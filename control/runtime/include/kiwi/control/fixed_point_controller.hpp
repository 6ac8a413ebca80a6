// DriveController in Q-format integers, for MCUs without an FPU (Cortex-M3).
// Same observer, control law, reference path and saturation as the float
// DriveController (drive_controller.hpp), step for step, so the two can be
// compared on the same inputs. Formats and pre-scaled gains come from the
// host (fixed_point_design.hpp); the tick uses int32 values, int64
// accumulators, a few 64-bit divisions (reference shaping, saturation) and an
// integer square root, no floating point.
#pragma once

#include <array>
#include <bit>
#include <concepts>
#include <cstdint>

#include "kiwi/control/fixed_point.hpp"
#include "kiwi/control/saturation.hpp"

namespace kiwi::control {

// Fraction bits of each signal (value = raw · 2^−bits).
struct FixedFormat {
  std::int8_t angle_bits = 28;        // rad (increments, angle error)
  std::int8_t speed_bits = 21;        // rad/s
  std::int8_t current_bits = 25;      // A
  std::int8_t voltage_bits = 24;      // V
  std::int8_t integrator_bits = 28;   // rad
  std::int8_t twist_bits = 24;        // m/s, m/s², m/s³ (ω weighted by l), and the command's rad/s
  std::int8_t wheel_accel_bits = 18;  // rad/s²
  std::int8_t force_bits = 20;        // N
};

using FixedVector = std::array<std::int32_t, 3>;

struct FixedControlInput {
  FixedVector wheel_angle_increment{};  // since the last tick, FixedFormat::angle_bits
  FixedVector motor_current{};          // current_bits
  bool currents_valid = false;
  std::int32_t bus_voltage = 0;  // voltage_bits
};

struct FixedControlOutput {
  FixedVector voltage{};  // voltage_bits
  FixedVector estimated_wheel_speed{};
  FixedVector estimated_current{};
  FixedVector angle_innovation{};
  bool voltage_saturated = false;
};

struct FixedGains {
  FixedFormat format;
  fixed::FixedMatrix<6, 9> predict;        // [ω i] ← [ω i u]
  fixed::FixedMatrix<3, 9> predict_angle;  // Δφ ← [ω i u]
  fixed::FixedMatrix<9, 6> observer_gain;  // [e ω i] ← [ν_φ ν_i]
  fixed::FixedMatrix<9, 3> observer_gain_angles;
  fixed::FixedMatrix<3, 9> feedback;                 // u ← [ω̃ ĩ z]
  fixed::FixedMatrix<3, 3> wheel_speeds_from_twist;  // ω ← weighted twist (ω·l)
  fixed::FixedMatrix<3, 3> wheel_accels_from_twist;  // α ← weighted twist accel
  fixed::FixedMatrix<3, 8> current_ref;              // i ← [ω_r α_r F_ξ F_η]
  fixed::FixedMatrix<3, 6> voltage_ff;               // u ← [i_r ω_r]
  fixed::FixedMatrix<3, 3> twist_from_wheel_speeds;  // weighted twist ← ω̂ (rotating-frame feedforward)
  fixed::FixedMatrix<3, 3> back_emf;                 // e ← ω̂
  FixedVector drive_limit{};                         // R·I_max per wheel, voltage_bits
  fixed::FixedScalar integrator_step;                // z increment ← speed reference (·ts)
  fixed::FixedScalar integrator_from_angle;          // z increment ← measured angle increment
  fixed::FixedScalar twist_step;                     // twist increment ← accel (·ts)
  fixed::FixedScalar weighted_from_rad_s;            // ω·l ← ω command
  fixed::FixedScalar force_from_twist_product;       // F ← (ω·l)·v  (·m/l)
  fixed::FixedScalar radians_per_count;              // angle increment ← encoder counts
  std::int32_t integrator_limit = 0;                 // integrator_bits
  std::int32_t wheel_speed_limit = 0;                // speed_bits
  std::int32_t accel_limit = 0;                      // twist_bits
  std::int32_t jerk_limit = 0;                       // twist_bits
  std::int32_t jerk_per_tick = 0;                    // twist_bits
  bool shaping = true;                               // false: the command is applied as a step
};

inline constexpr int kUnitBits = 30;  // saturation scale factor s in [0, 1]

namespace fixed {

// ⌊√v⌋ of a 32-bit value by Newton's iteration from a power of two not below
// the root: one hardware division a step on the M3, some five steps.
constexpr std::uint32_t isqrt32(std::uint32_t v) {
  if (v == 0) {
    return 0;
  }
  std::uint32_t x = std::uint32_t{1} << ((static_cast<unsigned>(std::bit_width(v)) + 1U) / 2U);
  std::uint32_t y = (x + v / x) / 2U;
  while (y < x) {
    x = y;
    y = (x + v / x) / 2U;
  }
  return x;
}

// ⌊√v⌋ of a 64-bit value: the root of its top 30 to 32 bits by isqrt32, then
// the remaining bit pairs digit by digit from that root and its remainder
// (about half the 64-bit digit steps of the whole value: M3 shaper −250
// instructions a tick, measured).
constexpr std::uint32_t isqrt(std::uint64_t v) {
  if ((v >> 32U) == 0) {
    return isqrt32(static_cast<std::uint32_t>(v));
  }
  // An even shift that leaves the top bits in 32.
  const auto shift = static_cast<unsigned>(std::bit_width(v) - 31) & ~1U;
  const std::uint32_t top = static_cast<std::uint32_t>(v >> shift);
  std::uint64_t root = isqrt32(top);
  std::uint64_t remainder = top - root * root;  // ≤ 2·root
  for (unsigned pair = shift / 2U; pair-- > 0U;) {
    remainder = (remainder << 2U) | ((v >> (2U * pair)) & 3U);
    const std::uint64_t trial = (root << 2U) | 1U;  // (2r + 1)² − (2r)²
    if (remainder >= trial) {
      remainder -= trial;
      root = (root << 1U) | 1U;
    } else {
      root <<= 1U;
    }
  }
  return static_cast<std::uint32_t>(root);
}

// |v|² exactly: three squares of int32 stay below 2^64.
constexpr std::uint64_t norm3_squared(const FixedVector& v) {
  std::uint64_t sum = 0;
  for (const auto c : v) {
    sum += static_cast<std::uint64_t>(std::int64_t{c} * c);
  }
  return sum;
}

// ⌊√squared⌋, saturated: three components near the ends of int32 have a norm beyond it.
constexpr std::int32_t root_of_squared(std::uint64_t squared) {
  const std::uint32_t root = isqrt(squared);
  return root > INT32_MAX ? INT32_MAX : static_cast<std::int32_t>(root);
}

inline std::int32_t norm3(const FixedVector& v) {
  return root_of_squared(norm3_squared(v));
}

// root_of_squared(squared) ≥ n without the root: ⌊√s⌋ ≥ n ⇔ s ≥ n² for an
// integer n ≥ 0 (n + 1 asks for "above n").
constexpr bool root_at_least(std::uint64_t squared, std::int64_t n) {
  if (n <= 0) {
    return true;
  }
  const auto bound = static_cast<std::uint64_t>(n);
  return squared >= bound * bound;
}

// Smallest right shift that brings every component into int32 (0 when they fit).
inline int fitting_shift(const std::array<std::int64_t, 3>& v) {
  std::int64_t largest = 0;
  for (const auto c : v) {
    const std::int64_t magnitude = c < 0 ? -c : c;
    largest = magnitude > largest ? magnitude : largest;
  }
  // (largest >> s) ≤ INT32_MAX ⇔ its bit width ≤ 31: no loop over the 64-bit shifts.
  const int width = static_cast<int>(std::bit_width(static_cast<std::uint64_t>(largest)));
  return width > 31 ? width - 31 : 0;
}

// v·num/den for each component, den > 0, truncated towards zero and saturated.
inline FixedVector scale(const FixedVector& v, std::int32_t num, std::int32_t den) {
  FixedVector out;
  for (std::size_t k = 0; k < 3; ++k) {
    const std::int64_t product = std::int64_t{v[k]} * num;
    const bool negative = product < 0;
    const std::uint64_t magnitude =
        negative ? 0U - static_cast<std::uint64_t>(product) : static_cast<std::uint64_t>(product);
    std::uint32_t q = 0;
    if (!divide_to_uint32(magnitude, static_cast<std::uint32_t>(den), q)) {
      q = UINT32_MAX;  // beyond 32 bits: saturates either way
    }
    if (negative) {
      out[k] = q >= 0x80000000U ? INT32_MIN : -static_cast<std::int32_t>(q);
    } else {
      out[k] = q > static_cast<std::uint32_t>(INT32_MAX) ? INT32_MAX : static_cast<std::int32_t>(q);
    }
  }
  return out;
}

// A limit's scale factor max(0, ⌊bound·2^kUnitBits / d⌋), within [0, 1]
// (2^kUnitBits), where the bound lies below s·d/2^kUnitBits for the present
// factor s ≤ 1: then the quotient is below s when bound and d share their
// sign, and 0 when they do not or d is 0 (no factor lets a bound of the
// other sign hold). In two 32-bit hardware divisions (divide_to_uint32),
// not the 64-bit library division; |bound| < 2^33, |d| ≤ 2^31.
[[gnu::noinline]] inline std::int64_t unit_fraction(std::int64_t bound, std::int64_t d) {
  constexpr std::int64_t kOne = std::int64_t{1} << kUnitBits;
  if (d == 0 || bound == 0 || (bound > 0) != (d > 0)) {
    return 0;
  }
  const auto numerator = static_cast<std::uint64_t>(bound > 0 ? bound : -bound) << kUnitBits;
  const auto denominator = static_cast<std::uint32_t>(d > 0 ? d : -d);
  std::uint32_t q = 0;
  return divide_to_uint32(numerator, denominator, q) && q < kOne ? std::int64_t{q} : kOne;
}

}  // namespace fixed

// Where the integer controller's gains live. A copy made at run time (sets
// built from a parameter file, the host's tests), or a constexpr set built
// into the image: then every entry, row shift and format is a constant the
// compiler folds into the tick (a 64-bit shift by a constant is three
// instructions on the M3, by a run-time amount a branch and some ten more).
class RunTimeFixedGains {
 public:
  explicit RunTimeFixedGains(const FixedGains& gains) : gains_(gains) {}
  [[nodiscard]] const FixedGains& get() const { return gains_; }

 private:
  FixedGains gains_;
};

template <const FixedGains& Gains>
struct BuiltInFixedGains {
  [[nodiscard]] static constexpr const FixedGains& get() { return Gains; }
};

template <typename GainSource = RunTimeFixedGains>
class BasicFixedPointDriveController {
 public:
  using Input = FixedControlInput;
  using Output = FixedControlOutput;
  using Twist = FixedVector;  // ξ̇, η̇ m/s and ω rad/s, FixedFormat::twist_bits
  using Gains = FixedGains;

  explicit BasicFixedPointDriveController(
      const FixedGains& gains) requires std::constructible_from<GainSource, const FixedGains&>
      : source_(gains), wheel_symmetric_(symmetric(source_.get())) {
    reset();
  }
  BasicFixedPointDriveController() requires std::default_initializable<GainSource>
      : wheel_symmetric_(symmetric(source_.get())) {
    reset();
  }

  void reset() {
    angle_error_ = {};
    dynamics_ = {};
    integrator_ = {};
    last_voltage_ = {};
    command_ = {};
    twist_ = {};
    accel_ = {};
    angle_innovation_ = {};
    measured_increment_ = {};
    bus_voltage_ = 0;
    twist_carry_ = {};
    integrator_carry_ = {};
  }

  void set_twist_command(const Twist& twist) {
    FixedVector weighted{twist[0], twist[1], gains().weighted_from_rad_s.apply(twist[2])};
    FixedVector wheels;
    gains().wheel_speeds_from_twist.apply(weighted.data(), wheels.data());
    std::int32_t fastest = 0;
    for (const auto w : wheels) {
      fastest = w > fastest ? w : (-w > fastest ? -w : fastest);
    }
    // fastest > 0 as well: a gain set with a negative limit must not divide by zero.
    command_ = fastest > gains().wheel_speed_limit && fastest > 0
                   ? fixed::scale(weighted, gains().wheel_speed_limit, fastest)
                   : weighted;
  }

  // Saturation mode and rotating-frame feedforward as in DriveController.
  void set_saturation_mode(SaturationMode mode) { saturation_mode_ = mode; }
  void set_rotating_frame_feedforward(bool enabled) { rotating_frame_feedforward_ = enabled; }

  // One tick: observe(in) then control(), as in DriveController.
  Output step(const Input& in) {
    observe(in);
    return control();
  }

  // Observer half of the tick (prediction over [ω i u], correction).
  void observe(const Input& in) {
    using fixed::add_sat;
    using fixed::sub_sat;
    // --- observer prediction over [ω i u].
    std::array<std::int32_t, 9> model_in{};
    for (std::size_t k = 0; k < 6; ++k) {
      model_in[k] = dynamics_[k];
    }
    for (std::size_t k = 0; k < 3; ++k) {
      model_in[6 + k] = last_voltage_[k];
    }
    std::array<std::int32_t, 6> predicted{};
    FixedVector predicted_increment;
    block_rows(gains().predict, model_in.data(), predicted.data());
    block_rows(gains().predict_angle, model_in.data(), predicted_increment.data());
    FixedVector predicted_error;
    std::array<std::int32_t, 6> innovation{};
    for (std::size_t k = 0; k < 3; ++k) {
      predicted_error[k] =
          add_sat(angle_error_[k], sub_sat(predicted_increment[k], in.wheel_angle_increment[k]));
      innovation[k] = -predicted_error[k];
      innovation[3 + k] = sub_sat(in.motor_current[k], predicted[3 + k]);
    }
    std::array<std::int32_t, 9> correction{};
    if (in.currents_valid) {
      block_rows(gains().observer_gain, innovation.data(), correction.data());
    } else {
      block_rows(gains().observer_gain_angles, innovation.data(), correction.data());
    }
    for (std::size_t k = 0; k < 3; ++k) {
      angle_error_[k] = add_sat(predicted_error[k], correction[k]);
      angle_innovation_[k] = innovation[k];
    }
    for (std::size_t k = 0; k < 6; ++k) {
      dynamics_[k] = add_sat(predicted[k], correction[3 + k]);
    }
    measured_increment_ = in.wheel_angle_increment;
    bus_voltage_ = in.bus_voltage;
  }

  // Control half of the tick, on the state observe() left.
  Output control() {
    using fixed::add_sat;
    using fixed::sub_sat;
    // The output is built at the end, each field once: a default-initialised
    // one costs a memset call on the M3.
    bool saturated = false;

    // --- reference and feedforward.
    shape();
    std::array<std::int32_t, 8> ref_in{};
    gains().wheel_speeds_from_twist.apply(twist_.data(), ref_in.data());  // ω_r
    gains().wheel_accels_from_twist.apply(accel_.data(), ref_in.data() + 3);
    if (rotating_frame_feedforward_) {  // else the force inputs stay 0
      // F = m·ω×v from the estimated twist (see DriveController), ω·l weighted:
      // (−(ωl)·v_η, (ωl)·v_ξ)·m/l.
      FixedVector twist;
      gains().twist_from_wheel_speeds.apply(dynamics_.data(), twist.data());
      ref_in[6] = gains().force_from_twist_product.apply(
          fixed::saturate_to_int32(-(std::int64_t{twist[2]} * twist[1]) >> gains().format.twist_bits));
      ref_in[7] = gains().force_from_twist_product.apply(
          fixed::saturate_to_int32((std::int64_t{twist[2]} * twist[0]) >> gains().format.twist_bits));
    }
    FixedVector current_ref;
    gains().current_ref.apply(ref_in.data(), current_ref.data());
    std::array<std::int32_t, 6> ff_in{current_ref[0], current_ref[1], current_ref[2],
                                      ref_in[0],      ref_in[1],      ref_in[2]};
    FixedVector voltage_ff;
    gains().voltage_ff.apply(ff_in.data(), voltage_ff.data());
    // R·i_h of the rotating-frame current alone: the force columns of
    // current_ref, then the current columns of voltage_ff.
    FixedVector hold_drive{};
    if (rotating_frame_feedforward_) {
      FixedVector hold_current;
      for (std::size_t r = 0; r < 3; ++r) {
        const auto& row = gains().current_ref.entry[r];
        const std::int64_t acc = std::int64_t{row[6]} * ref_in[6] + std::int64_t{row[7]} * ref_in[7];
        hold_current[r] = fixed::round_shift_to_int32(acc, gains().current_ref.shift[r]);
      }
      for (std::size_t r = 0; r < 3; ++r) {
        const auto& row = gains().voltage_ff.entry[r];
        std::int64_t acc = 0;
        for (std::size_t c = 0; c < 3; ++c) {
          acc += std::int64_t{row[c]} * hold_current[c];
        }
        hold_drive[r] = fixed::round_shift_to_int32(acc, gains().voltage_ff.shift[r]);
      }
    }

    // --- state feedback on the deviation, integrator z_k.
    std::array<std::int32_t, 9> deviation{};
    for (std::size_t k = 0; k < 3; ++k) {
      deviation[k] = sub_sat(dynamics_[k], ref_in[k]);
      deviation[3 + k] = sub_sat(dynamics_[3 + k], current_ref[k]);
      deviation[6 + k] = integrator_[k];
    }
    // In 64 bits: far from the command (a step) the demand exceeds the voltage
    // format, and saturating each wheel there would turn its direction.
    std::array<std::int64_t, 3> feedback{};
    block_rows(gains().feedback, deviation.data(), feedback.data());
    std::array<std::int64_t, 3> wide_demand{};
    for (std::size_t k = 0; k < 3; ++k) {
      wide_demand[k] = std::int64_t{voltage_ff[k]} - feedback[k];
    }

    // --- voltage and current limit (limit_keeping_torque_direction in saturation.hpp).
    const std::int32_t bus = bus_voltage_;
    FixedVector demand;
    std::int32_t largest = 0;
    const int demand_shift =
        saturation_mode_ == SaturationMode::clip_each_wheel ? 0 : fixed::fitting_shift(wide_demand);
    for (std::size_t k = 0; k < 3; ++k) {
      demand[k] = fixed::saturate_to_int32(wide_demand[k] >> demand_shift);  // keeps the direction
      const std::int32_t magnitude = demand[k] < 0 ? -demand[k] : demand[k];
      largest = magnitude > largest ? magnitude : largest;
    }
    if (saturation_mode_ == SaturationMode::keep_direction) {
      constexpr std::int64_t kOne = std::int64_t{1} << kUnitBits;
      FixedVector emf;
      gains().back_emf.apply(dynamics_.data(), emf.data());
      // A hold current beyond the limit is scaled down first.
      std::int64_t hold_scale = kOne;
      for (std::size_t k = 0; k < 3; ++k) {
        const std::int64_t magnitude = hold_drive[k] < 0 ? -std::int64_t{hold_drive[k]} : hold_drive[k];
        if (((magnitude * hold_scale) >> kUnitBits) > gains().drive_limit[k]) {
          hold_scale = fixed::unit_fraction(gains().drive_limit[k], magnitude);
        }
      }
      std::int64_t s = kOne;
      // Largest s with (a + s·d) not beyond ±limit on d's side; s only falls,
      // so one below 0 is 0 at once.
      auto shrink = [&s](std::int64_t a, std::int64_t d, std::int64_t limit) {
        const std::int64_t side = d > 0 ? limit : -limit;
        if (d != 0 && (a + ((d * s) >> kUnitBits) - side) * (d > 0 ? 1 : -1) > 0) {
          s = fixed::unit_fraction(side - a, d);
        }
      };
      FixedVector hold;
      std::array<std::int64_t, 3> wide_drive{};
      for (std::size_t k = 0; k < 3; ++k) {
        hold_drive[k] = fixed::saturate_to_int32((std::int64_t{hold_drive[k]} * hold_scale) >> kUnitBits);
        hold[k] = add_sat(emf[k], hold_drive[k]);
        wide_drive[k] = wide_demand[k] - hold[k];
      }
      const int drive_shift = fixed::fitting_shift(wide_drive);
      FixedVector drive;
      for (std::size_t k = 0; k < 3; ++k) {
        drive[k] = static_cast<std::int32_t>(wide_drive[k] >> drive_shift);
        shrink(hold_drive[k], drive[k], gains().drive_limit[k]);
        shrink(hold[k], drive[k], bus);
      }
      s = s < 0 ? 0 : s;
      saturated = s < kOne || hold_scale < kOne || drive_shift > 0;
      largest = 0;
      for (std::size_t k = 0; k < 3; ++k) {
        demand[k] = add_sat(hold[k], fixed::saturate_to_int32((std::int64_t{drive[k]} * s) >> kUnitBits));
        const std::int32_t magnitude = demand[k] < 0 ? -demand[k] : demand[k];
        largest = magnitude > largest ? magnitude : largest;
      }
    }
    FixedVector voltage = demand;
    if (largest > bus) {
      saturated = true;
      if (saturation_mode_ != SaturationMode::clip_each_wheel) {
        voltage = fixed::scale(demand, bus, largest);
      } else {
        for (std::size_t k = 0; k < 3; ++k) {
          voltage[k] = demand[k] > bus ? bus : (demand[k] < -bus ? -bus : demand[k]);
        }
      }
    }
    last_voltage_ = voltage;
    if (!saturated) {
      for (std::size_t k = 0; k < 3; ++k) {
        const std::int32_t increment =
            sub_sat(gains().integrator_step.apply_carrying(ref_in[k], integrator_carry_[k]),
                    gains().integrator_from_angle.apply(measured_increment_[k]));
        const std::int32_t z = add_sat(integrator_[k], increment);
        integrator_[k] = z > gains().integrator_limit
                             ? gains().integrator_limit
                             : (z < -gains().integrator_limit ? -gains().integrator_limit : z);
      }
    }
    return Output{voltage,
                  {dynamics_[0], dynamics_[1], dynamics_[2]},
                  {dynamics_[3], dynamics_[4], dynamics_[5]},
                  angle_innovation_,
                  saturated};
  }

  // True when the wheel-symmetric blocks run (the gains' every observer and
  // feedback block is of that form, as identical motors give), false for
  // differing motors (the dense rows): the same integers either way.
  [[nodiscard]] bool wheel_symmetric() const { return symmetric_rows(); }
  [[nodiscard]] const FixedVector& integrator() const { return integrator_; }
  [[nodiscard]] const FixedVector& weighted_twist_reference() const { return twist_; }
  [[nodiscard]] const FixedGains& gains() const { return source_.get(); }

 private:
  // ReferenceShaper::step in integers (weighted twist, so one format fits all three).
  void shape() {
    if (!gains().shaping) {
      twist_ = command_;
      accel_ = {};
      return;
    }
    FixedVector error;
    for (std::size_t k = 0; k < 3; ++k) {
      error[k] = fixed::sub_sat(command_[k], twist_[k]);
    }
    const std::int32_t distance = fixed::norm3(error);
    FixedVector target{};
    if (distance > 0) {
      const std::uint64_t braking_sq =
          static_cast<std::uint64_t>(2 * std::int64_t{gains().jerk_limit} * distance);
      const auto braking = static_cast<std::int32_t>(fixed::isqrt(braking_sq));
      const std::int32_t magnitude = braking < gains().accel_limit ? braking : gains().accel_limit;
      target = fixed::scale(error, magnitude, distance);
    }
    FixedVector change;
    for (std::size_t k = 0; k < 3; ++k) {
      change[k] = fixed::sub_sat(target[k], accel_[k]);
    }
    // The root only when the jerk limit acts.
    const std::uint64_t change_squared = fixed::norm3_squared(change);
    if (fixed::root_at_least(change_squared, std::int64_t{gains().jerk_per_tick} + 1)) {
      change = fixed::scale(change, gains().jerk_per_tick, fixed::root_of_squared(change_squared));
    }
    FixedVector step;
    for (std::size_t k = 0; k < 3; ++k) {
      accel_[k] = fixed::add_sat(accel_[k], change[k]);
      step[k] = gains().twist_step.apply_carrying(accel_[k], twist_carry_[k]);
    }
    if (fixed::root_at_least(fixed::norm3_squared(step), distance)) {
      twist_ = command_;
      accel_ = {};
      twist_carry_ = {};
      return;
    }
    for (std::size_t k = 0; k < 3; ++k) {
      twist_[k] = fixed::add_sat(twist_[k], step[k]);
    }
  }

  // Gains built into the image decide the form at compile time, so only
  // one is in it; gains copied at run time, at construction.
  [[nodiscard]] bool symmetric_rows() const {
    if constexpr (requires { GainSource::get(); }) {
      constexpr bool kSymmetric = symmetric(GainSource::get());
      return kSymmetric;
    } else {
      return wheel_symmetric_;
    }
  }
  // M·x of an observer or feedback matrix in the form its gains have:
  // saturated to int32, or wide (int64).
  template <int R, int C>
  [[gnu::always_inline]] void block_rows(const fixed::FixedMatrix<R, C>& m, const std::int32_t* x,
                                         std::int32_t* y) const {
    if (symmetric_rows()) {
      m.apply_symmetric(x, y);
    } else {
      m.apply_dense(x, y);
    }
  }
  template <int R, int C>
  [[gnu::always_inline]] void block_rows(const fixed::FixedMatrix<R, C>& m, const std::int32_t* x,
                                         std::int64_t* y) const {
    if (symmetric_rows()) {
      m.apply_symmetric_wide(x, y);
    } else {
      m.apply_wide(x, y);
    }
  }
  static constexpr bool symmetric(const FixedGains& g) {
    return g.predict.wheel_symmetric() && g.predict_angle.wheel_symmetric() &&
           g.observer_gain.wheel_symmetric() && g.observer_gain_angles.wheel_symmetric() &&
           g.feedback.wheel_symmetric();
  }

  [[no_unique_address]] GainSource source_;
  bool wheel_symmetric_ = false;
  FixedVector angle_error_{};
  std::array<std::int32_t, 6> dynamics_{};  // [ω̂ î]
  FixedVector integrator_{};
  FixedVector last_voltage_{};
  FixedVector command_{};  // weighted twist
  FixedVector twist_{};
  FixedVector accel_{};
  // Handed from observe() to control() within one tick.
  FixedVector angle_innovation_{};
  FixedVector measured_increment_{};
  std::int32_t bus_voltage_ = 0;
  // Rounding remainders of the two running sums (twist reference, integrator).
  std::array<std::int64_t, 3> twist_carry_{};
  std::array<std::int64_t, 3> integrator_carry_{};
  SaturationMode saturation_mode_ = SaturationMode::keep_direction;
  bool rotating_frame_feedforward_ = true;
};

using FixedPointDriveController = BasicFixedPointDriveController<>;

}  // namespace kiwi::control
