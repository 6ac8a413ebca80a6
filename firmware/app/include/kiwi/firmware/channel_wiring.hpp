// How each channel is wired: the motor_N_polarity and encoder_N_direction
// parameters. The tick applies them where it meets the hardware (the current
// sense and encoders it reads, the bridges it writes), so the controller, the
// safety checks, the capture and the telemetry all see a robot wired right.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>

#include "kiwi/firmware/float_bits.hpp"
#include "kiwi/firmware/parameters.hpp"

namespace kiwi::firmware {

class ChannelWiring {
 public:
  ChannelWiring() = default;
  explicit ChannelWiring(const Parameters& parameters) {
    constexpr ParameterIndex kPolarity[3] = {
        ParameterIndex::motor_1_polarity, ParameterIndex::motor_2_polarity, ParameterIndex::motor_3_polarity};
    constexpr ParameterIndex kDirection[3] = {ParameterIndex::encoder_1_direction,
                                              ParameterIndex::encoder_2_direction,
                                              ParameterIndex::encoder_3_direction};
    for (std::size_t c = 0; c < 3; ++c) {
      motor_polarity_[c] = Sign::negative_if(parameters.sign(kPolarity[c]) < 0);
      encoder_reversed_[c] = parameters.sign(kDirection[c]) < 0;
    }
  }

  // A bridge's current (the sense sits in the bridge) as its motor's current:
  // swapped leads reverse it.
  void currents_to_motor(Eigen::Vector3f& current_a) const {
    for (Eigen::Index c = 0; c < 3; ++c) {
      current_a(c) = motor_polarity_[static_cast<std::size_t>(c)].apply(current_a(c));
    }
  }

  // The motors' duties as the bridges must drive them.
  [[nodiscard]] std::array<float, 3> duties_to_bridge(std::array<float, 3> duty) const {
    for (std::size_t c = 0; c < 3; ++c) {
      duty[c] = motor_polarity_[c].apply(duty[c]);
    }
    return duty;
  }

  // An encoder's increment in its wheel's direction. Applied to increments,
  // not to the counters, so a parameter change never looks like a jump.
  [[nodiscard]] std::int16_t wheel_increment(std::size_t channel, std::int16_t counted) const {
    return encoder_reversed_[channel] ? static_cast<std::int16_t>(-counted) : counted;
  }

 private:
  std::array<Sign, 3> motor_polarity_{};
  std::array<bool, 3> encoder_reversed_{};
};

}  // namespace kiwi::firmware
