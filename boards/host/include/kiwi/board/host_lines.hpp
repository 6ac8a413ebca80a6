// Host stand-ins for the board's simple peripherals.
// - HostWatchdog: a POSIX timer on the process's CPU time; when it expires
//   without a kick the process prints why and exits with status 86, like a
//   reset. CPU time, because a board's watchdog counts time in which the
//   board runs: a process descheduled on a busy host is not hung, one that
//   spins without kicking is. A marker file (optional) lets the next start
//   report caused_last_reset().
// - HostDriverLines: the gate driver's enable output and fault input as
//   plain state a simulator or test can set.
#pragma once

#include <cstdint>

#include "kiwi/hal/driver_lines.hpp"
#include "kiwi/hal/watchdog.hpp"

namespace kiwi::board {

class HostWatchdog final : public hal::Watchdog {
 public:
  static constexpr int kExitStatus = 86;
  // marker_path may be null: then caused_last_reset() is always false.
  explicit HostWatchdog(const char* marker_path = nullptr);
  ~HostWatchdog();
  HostWatchdog(const HostWatchdog&) = delete;
  HostWatchdog& operator=(const HostWatchdog&) = delete;

  void start(std::uint32_t timeout_ms) override;
  void kick() override;
  [[nodiscard]] bool caused_last_reset() const override { return caused_last_reset_; }

 private:
  bool caused_last_reset_ = false;
  std::uint32_t timeout_ms_ = 0;
  bool started_ = false;
};

class HostDriverLines final : public hal::DriverLines {
 public:
  void set_enable(bool enabled) override { enabled_ = enabled; }
  [[nodiscard]] bool fault_asserted() const override { return fault_; }
  [[nodiscard]] bool enabled() const { return enabled_; }
  void inject_fault(bool asserted) { fault_ = asserted; }

 private:
  bool enabled_ = false;
  bool fault_ = false;
};

}  // namespace kiwi::board
