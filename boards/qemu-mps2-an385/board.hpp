// The emulated Cortex-M3 board (QEMU mps2-an385, no FPU): semihosting console
// and exit status, CMSDK TIMER0 as the instruction counter.
#pragma once

#include <cstdint>

#include "kiwi/hal/timing.hpp"
#include "semihosting_board.hpp"  // SemihostingConsole, console(), exit()

namespace kiwi::board {

inline constexpr const char* kDescription = "Cortex-M3 without FPU (QEMU mps2-an385)";

// TIMER0 counts down at the 25 MHz peripheral clock. Under -icount shift=0 one
// instruction is 1 ns of virtual time, so one count is exactly 40 instructions:
// cycle_count() returns counts x 40, deterministic, with 40-instruction
// granularity (averages over many ticks are exact to well under one instruction).
class CmsdkTimerClock final : public hal::MonotonicClock {
 public:
  void start();
  [[nodiscard]] std::uint64_t now_us() const override;
  [[nodiscard]] std::uint32_t cycle_count() const override;
  static constexpr std::uint32_t kTimerClockHz = 25'000'000;
  static constexpr std::uint32_t kInstructionsPerCount = 40;  // 1 GHz virtual instruction rate / 25 MHz
  static constexpr std::uint32_t kCoreClockHz = 25'000'000;
};

CmsdkTimerClock& clock();
void init();

}  // namespace kiwi::board
