#include "board.hpp"

#include "registers.hpp"

namespace kiwi::board {
namespace {

Tim2Clock g_clock;

}  // namespace

void Tim2Clock::start() {
  // On silicon the clock must be enabled first; QEMU ignores RCC (reads 0), so
  // never poll a ready bit here.
  mmio::write(f405::kRcc.APB1ENR_TIM2EN, 1);
  mmio::write(f405::kTim2.PSC, 0);
  mmio::write(f405::kTim2.ARR, 0xFFFFFFFFU);
  mmio::write(f405::kTim2.CR1, f405::kTim2.CR1_CEN.set());
}

std::uint32_t Tim2Clock::cycle_count() const {
  return mmio::read(f405::kTim2.CNT);
}

std::uint64_t Tim2Clock::now_us() const {
  return cycle_count() / (kCoreClockHz / 1'000'000U);
}

Tim2Clock& clock() {
  return g_clock;
}

void init() {
  g_clock.start();
}

}  // namespace kiwi::board
