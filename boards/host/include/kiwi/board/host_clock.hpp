// Host implementations of the simplest HAL pieces: a console on a file
// descriptor, a monotonic clock from CLOCK_MONOTONIC and a tick-cost clock
// from the thread's CPU time bounded by wall time.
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

// A tick's cost in nanoseconds from two clocks: each reading advances by the
// smaller of the thread's CPU time and the wall time since the last reading.
// CPU time leaves out time spent descheduled; wall time bounds a CPU clock
// that moves only in scheduler ticks (user-mode Linux's steps by 10 ms and
// would charge a whole step to the tick it lands in).
class TickCostCounter {
 public:
  std::uint32_t advance(std::uint64_t thread_cpu_ns, std::uint64_t wall_ns);

 private:
  bool started_ = false;
  std::uint64_t last_thread_cpu_ns_ = 0;
  std::uint64_t last_wall_ns_ = 0;
  std::uint32_t count_ns_ = 0;  // wraps, fine for differences
};

// What a board's cycle counter counts for an interrupt that nothing
// preempts (TickCostCounter's nanoseconds). A Linux process is descheduled at
// will; with this clock a preempted tick is not an overrun, a tick whose own
// work exceeds the period still is. One thread only: it keeps the last reading.
class HostThreadCpuClock final : public hal::MonotonicClock {
 public:
  [[nodiscard]] std::uint64_t now_us() const override;  // wall time, as HostClock
  [[nodiscard]] std::uint32_t cycle_count() const override;

 private:
  mutable TickCostCounter cost_;
};

}  // namespace kiwi::board
