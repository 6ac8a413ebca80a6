#include "kiwi/board/host_clock.hpp"

#include <time.h>
#include <unistd.h>

#include <algorithm>

namespace kiwi::board {
namespace {

std::uint64_t monotonic_ns() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::uint64_t>(now.tv_sec) * 1'000'000'000U + static_cast<std::uint64_t>(now.tv_nsec);
}

std::uint64_t thread_cpu_ns() {
  timespec now{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return static_cast<std::uint64_t>(now.tv_sec) * 1'000'000'000U + static_cast<std::uint64_t>(now.tv_nsec);
}

}  // namespace

void FdConsole::write(const char* text, std::size_t length) {
  while (length > 0) {
    const ssize_t written = ::write(fd_, text, length);
    if (written <= 0) {
      return;  // diagnostics only: never block or fail the caller
    }
    text += written;
    length -= static_cast<std::size_t>(written);
  }
}

std::uint64_t HostClock::now_us() const {
  return monotonic_ns() / 1000U;
}

std::uint32_t HostClock::cycle_count() const {
  return static_cast<std::uint32_t>(monotonic_ns());
}

std::uint64_t HostThreadCpuClock::now_us() const {
  return monotonic_ns() / 1000U;
}

std::uint32_t TickCostCounter::advance(std::uint64_t thread_cpu_ns, std::uint64_t wall_ns) {
  if (started_) {
    const std::uint64_t step_ns = std::min(thread_cpu_ns - last_thread_cpu_ns_, wall_ns - last_wall_ns_);
    count_ns_ += static_cast<std::uint32_t>(step_ns);
  }
  started_ = true;
  last_thread_cpu_ns_ = thread_cpu_ns;
  last_wall_ns_ = wall_ns;
  return count_ns_;
}

std::uint32_t HostThreadCpuClock::cycle_count() const {
  return cost_.advance(thread_cpu_ns(), monotonic_ns());
}

}  // namespace kiwi::board
