// A controller with the control contract (kiwi::control::DriveControllerContract)
// whose outputs a test sets: voltages proportional to
// the commanded twist's wheel speeds, speed estimates from the increments, and
// innovation or non-finite values on request. It records every call.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <limits>

namespace kiwi::fakes {

template <typename Scalar>
struct FakeControlInput {
  Eigen::Matrix<Scalar, 3, 1> wheel_angle_increment_rad;
  Eigen::Matrix<Scalar, 3, 1> motor_current_a;
  bool currents_valid = false;
  Scalar bus_voltage_v{};
};

template <typename Scalar>
struct FakeControlOutput {
  Eigen::Matrix<Scalar, 3, 1> voltage_v;
  Eigen::Matrix<Scalar, 3, 1> estimated_wheel_speed_rad_s;
  Eigen::Matrix<Scalar, 3, 1> estimated_current_a;
  Eigen::Matrix<Scalar, 3, 1> angle_innovation_rad;
  bool voltage_saturated = false;
};

class FakeController {
 public:
  using Vector = Eigen::Matrix<float, 3, 1>;
  using Input = FakeControlInput<float>;
  using Output = FakeControlOutput<float>;

  void reset() { ++resets; }
  void set_twist_command(const Vector& twist) { last_twist = twist; }
  FakeControlOutput<float> step(const FakeControlInput<float>& in) {
    ++steps;
    last_input = in;
    FakeControlOutput<float> out;
    out.voltage_v = volts_per_twist * last_twist + voltage_offset_v;
    out.estimated_wheel_speed_rad_s = in.wheel_angle_increment_rad / tick_s;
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
  FakeControlInput<float> last_input{};
};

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
