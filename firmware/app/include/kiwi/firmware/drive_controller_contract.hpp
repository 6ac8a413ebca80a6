// What the drive application needs of a controller, as a named concept (the
// shape of control/include/kiwi/control/drive_controller.hpp): reset(),
// set_twist_command(twist), Output step(const Input&), with the contract's
// fields in Input and Output, and optionally bool select_gain_set(index).
// DriveController<float>, PerWheelPiController<float>, a fixed-point adapter
// or a test fake all satisfy it.
#pragma once

#include <Eigen/Core>
#include <concepts>
#include <cstddef>
#include <type_traits>
#include <utility>

namespace kiwi::firmware {

template <typename C>
using ControllerScalar = std::remove_cvref_t<decltype(std::declval<typename C::Input&>().bus_voltage_v)>;

template <typename C>
concept DriveControllerContract =
    requires(C& c, const typename C::Input& in, typename C::Input& fields, const typename C::Output& out,
             const Eigen::Matrix<ControllerScalar<C>, 3, 1>& twist) {
      c.reset();
      c.set_twist_command(twist);
      { c.step(in) } -> std::same_as<typename C::Output>;
      fields.wheel_angle_increment_rad;
      fields.motor_current_a;
      fields.currents_valid;
      fields.bus_voltage_v;
      out.voltage_v;
      out.estimated_wheel_speed_rad_s;
      out.estimated_current_a;
      out.angle_innovation_rad;
      out.voltage_saturated;
    };

// Controllers with more than one gain set choose one on enable.
template <typename C>
concept HasGainSets = requires(C& c) {
  { c.select_gain_set(std::size_t{}) } -> std::convertible_to<bool>;
};

}  // namespace kiwi::firmware
