// Nucleo-G474RE composition root: the robot built into this board's images
// and each image's application configuration.
#pragma once

#include <cstddef>
#include <cstdint>

#include "kiwi/firmware/app_config.hpp"
#include "kiwi/model/builtin_parameters.hpp"
#include "nucleo-g474re/board_config.hpp"

namespace kiwi::images::nucleo_g474re {

// model/params/ethon-realistic.csv, the set the build-time gains are designed
// for (control/CMakeLists.txt), until a parameter file for the real robot exists.
inline model::Parameters robot() {
  return model::ethon_realistic_parameters();
}

inline constexpr std::uint32_t kCyclesPerUs = board::g474::kSysclkHz / 1'000'000U;
// kiwi-plant's default exchange rate: the HIL image ticks once per sample.
inline constexpr std::uint32_t kHilTickPeriodUs = 1000;

// The capture buffer of both images: 2048 samples of 18 bytes (36 KiB of the
// 128 KiB SRAM): 0.1 s at the 20 kHz tick, 2 s decimated to 1 kHz.
inline constexpr std::size_t kCaptureSamples = 2048;

// The drive image: TIM1's 20 kHz update is the tick; the watchdog is kicked every tick.
inline firmware::AppConfig drive_configuration() {
  return firmware::app_config_from(robot(), {board::g474::kPwmPeriodUs, kCyclesPerUs, 20});
}

// The HIL image: lock-step waits for the plant as long as it takes, so no watchdog.
inline firmware::AppConfig hil_configuration() {
  return firmware::app_config_from(robot(), {kHilTickPeriodUs, kCyclesPerUs, 0});
}

}  // namespace kiwi::images::nucleo_g474re
