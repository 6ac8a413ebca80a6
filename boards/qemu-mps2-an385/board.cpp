#include "board.hpp"

#include "registers.hpp"

namespace kiwi::board {
namespace {

CmsdkTimerClock g_clock;

}  // namespace

void CmsdkTimerClock::start() {
  mmio::write(mps2::kTimer0.CTRL, 0);
  mmio::write(mps2::kTimer0.RELOAD, 0xFFFFFFFFU);
  mmio::write(mps2::kTimer0.VALUE, 0xFFFFFFFFU);
  mmio::write(mps2::kTimer0.CTRL, mps2::kTimer0.CTRL_EN.set());
}

std::uint32_t CmsdkTimerClock::cycle_count() const {
  // Down-counter: elapsed counts = ~VALUE; wraps after 2^32 / 25 MHz = 172 s.
  return ~mmio::read(mps2::kTimer0.VALUE) * kInstructionsPerCount;
}

std::uint64_t CmsdkTimerClock::now_us() const {
  return static_cast<std::uint64_t>(~mmio::read(mps2::kTimer0.VALUE)) / (kTimerClockHz / 1'000'000U);
}

CmsdkTimerClock& clock() {
  return g_clock;
}

void init() {
  g_clock.start();
}

}  // namespace kiwi::board
