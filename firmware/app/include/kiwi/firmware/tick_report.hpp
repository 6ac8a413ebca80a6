// What the last tick measured and estimated: written by the drive tick, read
// by the telemetry and the application's accessors.
#pragma once

#include <cstdint>

#include "kiwi/firmware/motion_limits.hpp"

namespace kiwi::firmware {

struct TickReport {
  float bus_voltage_v = 0.0F;
  Vector3f applied_voltage_v = Vector3f::Zero();
  Vector3f wheel_speed_rad_s = Vector3f::Zero();
  Vector3f motor_current_a = Vector3f::Zero();
  bool voltage_saturated = false;
  // Tick times in the board's clock cycles (MonotonicClock::cycle_count: DWT
  // CYCCNT on the G474), kept as integers so the tick converts nothing: the
  // last tick's, and the largest, sum and count since the last BusTiming frame.
  std::uint32_t last_tick_cycles = 0;
  std::uint32_t max_tick_cycles = 0;
  std::uint64_t sum_tick_cycles = 0;
  std::uint32_t timed_ticks = 0;
  std::uint32_t overrun_count = 0;

  // The last tick's time on a clock of `cycles_per_us` (not in the tick: it divides).
  [[nodiscard]] float last_tick_time_us(std::uint32_t cycles_per_us) const {
    return static_cast<float>(last_tick_cycles) / static_cast<float>(cycles_per_us == 0 ? 1U : cycles_per_us);
  }
};

}  // namespace kiwi::firmware
