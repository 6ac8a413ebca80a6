// The application's configuration and the one function that builds it from a
// robot's model parameters and a board's timing (every image's composition
// root calls it, so no image can leave a constant out).
#pragma once

#include <cmath>
#include <cstdint>

#include "kiwi/firmware/winding_constants.hpp"
#include "kiwi/model/drivetrain.hpp"
#include "kiwi/model/parameters.hpp"

namespace kiwi::firmware {

struct AppConfig {
  model::Geometry geometry;                   // for the twist estimate, wheel-speed mode and odometry
  float encoder_counts_per_wheel_rev = 0.0F;  // quadrature counts per wheel revolution
  std::uint32_t tick_period_us = 1000;        // must match the controller's sample time
  std::uint32_t cycles_per_us = 1;            // rate of MonotonicClock::cycle_count
  std::uint32_t watchdog_timeout_ms = 0;      // 0: the application does not start the watchdog
  std::uint32_t max_frames_per_poll = 32;     // bounds the time one poll_can() takes
  // Motor constants per wheel for the current-sense plausibility checks
  // (open circuit, winding equation); a missing one (0) switches those
  // checks off.
  WindingConstants motor_constants;
  // The body deceleration (weighted twist norm, m/s²) the parameter set's
  // current limit gives in the worst direction: what the excursion bound
  // plans its braking with (excitation_run.hpp). 0: not known.
  float full_current_decel_m_s2 = 0.0F;
};

// What the board decides: how often the tick runs, what its cycle counter
// counts, and how long the watchdog waits (0: not started).
struct BoardTiming {
  std::uint32_t tick_period_us = 0;
  std::uint32_t cycles_per_us = 0;
  std::uint32_t watchdog_timeout_ms = 0;
};

inline AppConfig app_config_from(const model::Parameters& parameters, const BoardTiming& timing) {
  AppConfig config;
  config.geometry = parameters.geometry;
  config.encoder_counts_per_wheel_rev = static_cast<float>(parameters.encoder_counts_per_wheel_rev());
  config.tick_period_us = timing.tick_period_us;
  config.cycles_per_us = timing.cycles_per_us;
  config.watchdog_timeout_ms = timing.watchdog_timeout_ms;
  config.motor_constants = winding_constants_from(parameters);
  const double current_per_accel = model::worst_current_per_twist_accel(parameters);
  if (current_per_accel > 0.0 && std::isfinite(current_per_accel)) {
    config.full_current_decel_m_s2 =
        static_cast<float>(parameters.electronics.current_limit_a / current_per_accel);
  }
  return config;
}

}  // namespace kiwi::firmware
