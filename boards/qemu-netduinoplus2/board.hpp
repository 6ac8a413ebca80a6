// The emulated STM32F405 board (QEMU netduinoplus2): semihosting console and
// exit status, TIM2 as a free-running cycle counter (one count per instruction
// under -icount shift=0).
#pragma once

#include <cstdint>

#include "kiwi/hal/timing.hpp"
#include "semihosting_board.hpp"  // SemihostingConsole, console(), exit()

namespace kiwi::board {

inline constexpr const char* kDescription = "STM32F405 (QEMU netduinoplus2), FPU enabled";

// TIM2 counting at the core clock. Has no tick interrupt: the emulated run
// drives the control loop itself.
class Tim2Clock final : public hal::MonotonicClock {
 public:
  void start();
  [[nodiscard]] std::uint64_t now_us() const override;
  [[nodiscard]] std::uint32_t cycle_count() const override;
  static constexpr std::uint32_t kCoreClockHz = 168'000'000;
};

Tim2Clock& clock();
void init();

}  // namespace kiwi::board
