// The contract between the drive application and its controller, named. Every
// tick the application hands over the sensors in SI units (Input) and applies
// what comes back (Output); between ticks it resets the controller and sets
// the twist command. DriveController, PerWheelPiController, FixedPointAdapter
// and the firmware tests' fake provide it.
#pragma once

#include <Eigen/Core>
#include <array>
#include <concepts>
#include <cstdint>
#include <type_traits>
#include <utility>

namespace kiwi::control {

// The scalar of a controller's signals (float on the boards) and its 3-vector.
template <typename Controller>
using ControllerScalar =
    std::remove_cvref_t<decltype(std::declval<typename Controller::Input&>().bus_voltage_v)>;
template <typename Controller>
using ControllerVector = Eigen::Matrix<ControllerScalar<Controller>, 3, 1>;

// A controller that takes the encoder increments as the encoders counted them
// (wheel_increment_counts) and scales them itself, by the radians per count
// its drive sets: the fixed-point adapter, into its angle format with no float
// between. Every other controller takes them in radians (wheel_angle_increment_rad).
template <typename C>
concept TakesEncoderCounts = requires(C& controller, typename C::Input& in,
                                      const std::array<std::int16_t, 3>& counts) {
  in.wheel_increment_counts = counts;
  controller.set_radians_per_count(1.0F);
};

template <typename C>
concept DriveControllerContract = requires {
  typename C::Input;
  typename C::Output;
}
&&std::floating_point<ControllerScalar<C>>&& requires(C& controller, const typename C::Input& in,
                                                      const typename C::Output& out,
                                                      const ControllerVector<C>& twist) {
  controller.reset();
  controller.set_twist_command(twist);  // ξ̇, η̇ m/s, ω rad/s
  { controller.step(in) } -> std::same_as<typename C::Output>;
  // Input: since the last tick, per wheel.
  requires TakesEncoderCounts<C> || requires {
    { in.wheel_angle_increment_rad } -> std::convertible_to<ControllerVector<C>>;
  };
  { in.motor_current_a } -> std::convertible_to<ControllerVector<C>>;
  { in.currents_valid } -> std::convertible_to<bool>;
  // Output: what the bridges apply, and the observer's estimates.
  { out.voltage_v } -> std::convertible_to<ControllerVector<C>>;
  { out.estimated_wheel_speed_rad_s } -> std::convertible_to<ControllerVector<C>>;
  { out.estimated_current_a } -> std::convertible_to<ControllerVector<C>>;
  { out.angle_innovation_rad } -> std::convertible_to<ControllerVector<C>>;
  { out.voltage_saturated } -> std::convertible_to<bool>;
};

// A controller whose outputs are finite by construction declares it
// (kOutputsAlwaysFinite: the fixed-point adapter, whose outputs are int32
// converted to float); the application skips only those controllers' output
// finiteness checks, every other controller's outputs are checked.
template <typename C>
concept FiniteOutputs = requires {
  requires C::kOutputsAlwaysFinite;
};

}  // namespace kiwi::control
