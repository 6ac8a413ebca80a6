// The motor constants the current-sense checks compare the winding against
// (u − k_e·ω = R·i, safety_monitor.hpp), per wheel: an identified robot's
// motors differ. They come from the parameter file the drive started with,
// or from the uploaded gain set it runs, which was designed from the
// identified file and carries its R and k_e.
#pragma once

#include <array>
#include <cstddef>

#include "kiwi/control/drive_gains.hpp"
#include "kiwi/model/parameters.hpp"

namespace kiwi::firmware {

struct WindingConstants {
  std::array<float, 3> back_emf_v_per_rad_s{};  // per wheel rad/s: k_e seen through the gear
  std::array<float, 3> resistance_ohm{};        // winding + bridge

  // Every wheel has both constants: the winding checks can run.
  [[nodiscard]] bool complete() const {
    bool all = true;
    for (std::size_t w = 0; w < 3; ++w) {
      all = all && back_emf_v_per_rad_s[w] > 0.0F && resistance_ohm[w] > 0.0F;
    }
    return all;
  }
};

// A wheel rad/s turns the motor 1/gear_ratio rad/s.
inline WindingConstants winding_constants_from(const model::Parameters& parameters) {
  WindingConstants constants;
  for (std::size_t w = 0; w < 3; ++w) {
    constants.back_emf_v_per_rad_s[w] =
        static_cast<float>(parameters.motors[w].speed_constant_v_s_per_rad / parameters.gear_ratio);
    constants.resistance_ohm[w] = static_cast<float>(parameters.motors[w].resistance_ohm);
  }
  return constants;
}

// The constants a gain set was designed with (its feedforward's).
template <typename Scalar>
WindingConstants winding_constants_from(const control::DriveGains<Scalar>& gains) {
  WindingConstants constants;
  for (std::size_t w = 0; w < 3; ++w) {
    const auto i = static_cast<Eigen::Index>(w);
    constants.back_emf_v_per_rad_s[w] = static_cast<float>(gains.back_emf_v_per_rad_s(i));
    constants.resistance_ohm[w] = static_cast<float>(gains.resistance_ohm(i));
  }
  return constants;
}

}  // namespace kiwi::firmware
