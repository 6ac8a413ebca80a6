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
  Vector3f twist_estimate = Vector3f::Zero();
  bool voltage_saturated = false;
  float last_tick_time_us = 0.0F;
  float max_tick_time_us = 0.0F;  // since the last BusTiming frame
  std::uint32_t overrun_count = 0;
};

}  // namespace kiwi::firmware
