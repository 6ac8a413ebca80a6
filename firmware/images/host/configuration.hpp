// Host composition root (kiwi-fw, the drive application as a Linux process):
// the application configuration for each plant it runs against.
#pragma once

#include <cstddef>
#include <cstdint>

#include "kiwi/firmware/app_config.hpp"
#include "kiwi/model/parameters.hpp"

namespace kiwi::images::host {

// The capture buffer: 21844 samples (384 KiB), the most the download's
// 16-bit frame index reaches (a two-frame header, three frames a sample):
// 21.8 s at 1 kHz.
inline constexpr std::size_t kCaptureSamples = 21844;

// --plant sim: a real-time timerfd tick; the tick cost is thread CPU time in ns.
inline firmware::AppConfig simulated_plant_configuration(const model::Parameters& robot,
                                                         std::uint32_t tick_period_us) {
  return firmware::app_config_from(robot, {tick_period_us, 1000, 1000});
}

// --plant hil: simulated time in µs, one tick per sensor sample; a lock-step
// drive waits for its plant as long as it takes, so no watchdog.
inline firmware::AppConfig hil_configuration(const model::Parameters& robot, std::uint32_t tick_period_us) {
  return firmware::app_config_from(robot, {tick_period_us, 1, 0});
}

}  // namespace kiwi::images::host
