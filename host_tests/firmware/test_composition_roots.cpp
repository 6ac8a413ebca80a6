// Every shipped image's configuration, built by its board's composition root:
// no safety check may be switched off by a constant left at zero.
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "host/configuration.hpp"
#include "kiwi/firmware/app_config.hpp"
#include "kiwi/firmware/capture_download.hpp"
#include "kiwi/model/builtin_parameters.hpp"
#include "nucleo-g474re/configuration.hpp"

// CppUTest last: it redefines new.
#include "CppUTest/TestHarness.h"

namespace {

using kiwi::firmware::AppConfig;

enum class Clock { real_time, lock_step };

struct Image {
  const char* name;
  AppConfig config;
  Clock clock;
};

// The constants whose zero switches a check off, by name. A lock-step image's
// time stands still while it waits for its plant, so it runs no watchdog.
std::string checks_switched_off(const AppConfig& config, Clock clock) {
  std::string off;
  const auto add = [&off](bool is_off, const char* what) {
    if (is_off) {
      off += off.empty() ? what : std::string(", ") + what;
    }
  };
  add(!config.motor_constants.complete(), "motor_constants (open circuit, current sense)");
  add(!(config.encoder_counts_per_wheel_rev > 0.0F), "encoder_counts_per_wheel_rev (speeds, stall)");
  add(config.tick_period_us == 0, "tick_period_us (every timed trip)");
  add(config.cycles_per_us == 0, "cycles_per_us (overrun)");
  add(!(config.geometry.wheel_radius_m > 0.0), "geometry (wheel-speed limits)");
  add(clock == Clock::real_time && config.watchdog_timeout_ms == 0, "watchdog_timeout_ms");
  return off;
}

std::vector<Image> shipped_images() {
  const auto robot = kiwi::model::ethon_paper_parameters();
  return {
      {"kiwidrive-nucleo-g474re-drive", kiwi::images::nucleo_g474re::drive_configuration(), Clock::real_time},
      {"kiwidrive-nucleo-g474re-hil", kiwi::images::nucleo_g474re::hil_configuration(), Clock::lock_step},
      {"kiwi-fw --plant sim", kiwi::images::host::simulated_plant_configuration(robot, 1000),
       Clock::real_time},
      {"kiwi-fw --plant hil", kiwi::images::host::hil_configuration(robot, 1000), Clock::lock_step},
  };
}

}  // namespace

TEST_GROUP(CompositionRoot){};

TEST(CompositionRoot, EveryShippedImageHasEverySafetyCheckOn) {
  for (const Image& image : shipped_images()) {
    STRCMP_EQUAL_TEXT("", checks_switched_off(image.config, image.clock).c_str(), image.name);
  }
}

TEST(CompositionRoot, AConstantLeftAtZeroIsFound) {
  AppConfig config = kiwi::images::nucleo_g474re::drive_configuration();
  config.motor_constants.resistance_ohm[2] = 0.0F;
  config.watchdog_timeout_ms = 0;
  STRCMP_EQUAL("motor_constants (open circuit, current sense), watchdog_timeout_ms",
               checks_switched_off(config, Clock::real_time).c_str());
}

TEST(CompositionRoot, MotorConstantsAreEachMotorsSeenThroughTheGear) {
  auto robot = kiwi::model::ethon_realistic_parameters();
  // An identified robot's motors differ.
  robot.motors[1].resistance_ohm *= 1.3;
  robot.motors[2].speed_constant_v_s_per_rad *= 0.8;
  const AppConfig config = kiwi::firmware::app_config_from(robot, {50, 170, 20});
  for (std::size_t w = 0; w < 3; ++w) {
    // A wheel rad/s turns the motor 1/gear_ratio rad/s.
    DOUBLES_EQUAL(robot.motors[w].speed_constant_v_s_per_rad / robot.gear_ratio,
                  config.motor_constants.back_emf_v_per_rad_s[w], 1e-6);
    DOUBLES_EQUAL(robot.motors[w].resistance_ohm, config.motor_constants.resistance_ohm[w], 1e-6);
  }
  DOUBLES_EQUAL(robot.encoder_counts_per_wheel_rev(), config.encoder_counts_per_wheel_rev, 1e-3);
  LONGS_EQUAL(50, config.tick_period_us);
  LONGS_EQUAL(170, config.cycles_per_us);
  LONGS_EQUAL(20, config.watchdog_timeout_ms);
}

TEST(CompositionRoot, TheG474DriveImageTicksAtThePwmRateOnTheCoreClock) {
  const AppConfig config = kiwi::images::nucleo_g474re::drive_configuration();
  LONGS_EQUAL(kiwi::board::g474::kPwmPeriodUs, config.tick_period_us);
  LONGS_EQUAL(170, config.cycles_per_us);
  LONGS_EQUAL(kiwi::images::nucleo_g474re::kHilTickPeriodUs,
              kiwi::images::nucleo_g474re::hil_configuration().tick_period_us);
}

TEST(CompositionRoot, EveryCaptureBufferIsReachableByTheDownloadsFrameIndex) {
  // CaptureData counts frames in 16 bits: the header's, then three a sample.
  constexpr std::size_t kFrameIndexes = 65536;
  for (const std::size_t samples :
       {kiwi::images::host::kCaptureSamples, kiwi::images::nucleo_g474re::kCaptureSamples}) {
    CHECK(samples > 0);
    CHECK(kiwi::firmware::kCaptureHeaderFrames + samples * kiwi::firmware::kCaptureFramesPerSample <=
          kFrameIndexes);
  }
}
