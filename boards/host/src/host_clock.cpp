#include "kiwi/board/host_clock.hpp"

#include <time.h>
#include <unistd.h>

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

std::uint32_t HostThreadCpuClock::cycle_count() const {
  return static_cast<std::uint32_t>(thread_cpu_ns());
}

}  // namespace kiwi::board
