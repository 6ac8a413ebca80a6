// Host implementations of the simplest HAL pieces: a console on a file
// descriptor, a monotonic clock from CLOCK_MONOTONIC and a tick-cost clock
// from the thread's CPU time.
#pragma once

#include "kiwi/hal/console.hpp"
#include "kiwi/hal/timing.hpp"

namespace kiwi::board {

class FdConsole final : public hal::Console {
 public:
  explicit FdConsole(int fd) : fd_(fd) {}
  void write(const char* text, std::size_t length) override;

 private:
  int fd_;
};

class HostClock final : public hal::MonotonicClock {
 public:
  [[nodiscard]] std::uint64_t now_us() const override;
  // Nanoseconds truncated to 32 bits: wraps every 4.3 s, fine for differences.
  [[nodiscard]] std::uint32_t cycle_count() const override;
};

// Counts the calling thread's CPU time in nanoseconds: what a board's cycle
// counter counts for an interrupt that nothing preempts. A Linux process is
// descheduled at will; with this clock a preempted tick is not an overrun,
// a tick whose own work exceeds the period still is.
class HostThreadCpuClock final : public hal::MonotonicClock {
 public:
  [[nodiscard]] std::uint64_t now_us() const override;  // wall time, as HostClock
  [[nodiscard]] std::uint32_t cycle_count() const override;
};

}  // namespace kiwi::board
