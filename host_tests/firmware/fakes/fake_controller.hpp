// A controller with the control contract (kiwi::control::DriveControllerContract)
// whose outputs a test sets: voltages proportional to
// the commanded twist's wheel speeds, speed estimates from the increments, and
// innovation or non-finite values on request. It records every call.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace kiwi::fakes {

template <typename Scalar>
struct FakeControlInput {
  Eigen::Matrix<Scalar, 3, 1> wheel_angle_increment_rad;
  Eigen::Matrix<Scalar, 3, 1> motor_current_a;
  bool currents_valid = false;
  Scalar bus_voltage_v{};
};

// The Input of a controller that takes the increments as counted
// (kiwi::control::TakesEncoderCounts).
struct FakeCountedInput {
  std::array<std::int16_t, 3> wheel_increment_counts{};
  Eigen::Matrix<float, 3, 1> motor_current_a;
  bool currents_valid = false;
  float bus_voltage_v{};
};

template <typename Scalar>
struct FakeControlOutput {
  Eigen::Matrix<Scalar, 3, 1> voltage_v;
  Eigen::Matrix<Scalar, 3, 1> estimated_wheel_speed_rad_s;
  Eigen::Matrix<Scalar, 3, 1> estimated_current_a;
  Eigen::Matrix<Scalar, 3, 1> angle_innovation_rad;
  bool voltage_saturated = false;
};

template <typename In>
class BasicFakeController {
 public:
  using Vector = Eigen::Matrix<float, 3, 1>;
  using Input = In;
  using Output = FakeControlOutput<float>;
  static constexpr bool kTakesCounts = requires(const In& in) { in.wheel_increment_counts; };

  void reset() { ++resets; }
  void set_twist_command(const Vector& twist) { last_twist = twist; }
  void set_radians_per_count(float scale) requires kTakesCounts { radians_per_count = scale; }
  FakeControlOutput<float> step(const In& in) {
    ++steps;
    last_input = in;
    FakeControlOutput<float> out;
    out.voltage_v = volts_per_twist * last_twist + voltage_offset_v;
    if constexpr (kTakesCounts) {
      for (Eigen::Index w = 0; w < 3; ++w) {
        out.estimated_wheel_speed_rad_s(w) =
            static_cast<float>(in.wheel_increment_counts[static_cast<std::size_t>(w)]) * radians_per_count /
            tick_s;
      }
    } else {
      out.estimated_wheel_speed_rad_s = in.wheel_angle_increment_rad / tick_s;
    }
    out.estimated_current_a = estimated_current_a;
    out.angle_innovation_rad = innovation_rad;
    out.voltage_saturated = saturated;
    if (produce_nan) {
      out.voltage_v(1) = std::numeric_limits<float>::quiet_NaN();
    }
    return out;
  }

  // What the test sets.
  float volts_per_twist = 2.0F;
  Vector voltage_offset_v = Vector::Zero();
  float tick_s = 0.001F;
  Vector estimated_current_a = Vector::Zero();
  Vector innovation_rad = Vector::Zero();
  bool saturated = false;
  bool produce_nan = false;

  // What the application did.
  int resets = 0;
  int steps = 0;
  Vector last_twist = Vector::Zero();
  In last_input{};
  float radians_per_count = 0.0F;  // kTakesCounts: what the drive set
};

using FakeController = BasicFakeController<FakeControlInput<float>>;
using FakeCountingController = BasicFakeController<FakeCountedInput>;

// The same with gain sets: select_gain_set accepts 0..gain_sets-1.
class FakeGainSetController : public FakeController {
 public:
  bool select_gain_set(std::size_t index) {
    selected = index;
    return index < gain_sets;
  }
  std::size_t gain_sets = 2;
  std::size_t selected = 99;
};

}  // namespace kiwi::fakes
