// The fixed-point controller of the emulated Cortex-M3 run: the run-time float
// adapter (kiwi/control/fixed_point_adapter.hpp) over the integer controller,
// whose two halves are functions of their own so that their disassembly can be
// checked for floating point (tick_disassembly_check.py) and their
// instructions counted without the float conversions around them.
#pragma once

#include <cstdint>

#include "kiwi/control/fixed_point_adapter.hpp"
#include "kiwi/control/fixed_point_controller.hpp"
#include "kiwi/control/gains/ethon_realistic_20khz.hpp"
#include "kiwi/hal/timing.hpp"

namespace kiwi::closed_loop {

namespace scenario_gains = control::gains::ethon_realistic_20khz;

// The image's gains are built in, so the compiler folds them into the tick.
using ImageFixedPointController =
    control::BasicFixedPointDriveController<control::BuiltInFixedGains<scenario_gains::kFixed>>;

[[gnu::noinline]] inline void fixed_point_observe(ImageFixedPointController& controller,
                                                  const control::FixedControlInput& in) {
  controller.observe(in);
}
[[gnu::noinline]] inline control::FixedControlOutput fixed_point_control(
    ImageFixedPointController& controller) {
  return controller.control();
}

// The integer controller with its halves counted on a clock (the target's
// instruction counter): two clock reads per half.
class CountedFixedPointCore {
 public:
  using Input = control::FixedControlInput;
  using Output = control::FixedControlOutput;
  using Twist = control::FixedVector;
  static constexpr std::uint32_t kClockReadsPerStep = 4;

  void reset() { controller_.reset(); }
  void set_twist_command(const Twist& twist) { controller_.set_twist_command(twist); }
  void observe(const Input& in) {
    const std::uint32_t start = read_clock();
    fixed_point_observe(controller_, in);
    last_observe_ = read_clock() - start;
  }
  Output control() {
    const std::uint32_t start = read_clock();
    const Output out = fixed_point_control(controller_);
    last_control_ = read_clock() - start;
    return out;
  }

  void measure_with(const hal::MonotonicClock& clock) { clock_ = &clock; }
  [[nodiscard]] const control::FixedGains& gains() const { return controller_.gains(); }
  [[nodiscard]] std::uint32_t last_observe() const { return last_observe_; }
  [[nodiscard]] std::uint32_t last_control() const { return last_control_; }

 private:
  [[nodiscard]] std::uint32_t read_clock() const { return clock_ != nullptr ? clock_->cycle_count() : 0U; }

  ImageFixedPointController controller_;
  const hal::MonotonicClock* clock_ = nullptr;
  std::uint32_t last_observe_ = 0;
  std::uint32_t last_control_ = 0;
};

// What the closed loop runs: the adapter, taking the encoder increments as
// counted, and the counts of its integer halves.
class FixedPointFirmwareController
    : public control::FixedPointAdapter<float, CountedFixedPointCore, control::EncoderIncrements::counts> {
 public:
  using FixedPointAdapter::FixedPointAdapter;

  void measure_with(const hal::MonotonicClock& clock) { core().measure_with(clock); }
  [[nodiscard]] std::uint32_t last_observe_core() const { return core().last_observe(); }
  [[nodiscard]] std::uint32_t last_control_core() const { return core().last_control(); }
  static constexpr std::uint32_t kClockReadsPerStep = CountedFixedPointCore::kClockReadsPerStep;
};

}  // namespace kiwi::closed_loop
