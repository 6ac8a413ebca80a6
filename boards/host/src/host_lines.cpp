#include "kiwi/board/host_lines.hpp"

#include <fcntl.h>
#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>

namespace kiwi::board {
namespace {

// One watchdog per process, as on the target; the signal handler needs it global.
timer_t g_timer{};
char g_marker_path[256]{};

void on_watchdog_expiry(int /*signal*/) {
  static const char kMessage[] = "watchdog: not kicked in time, resetting (exit 86)\n";
  (void)!::write(STDERR_FILENO, kMessage, sizeof kMessage - 1);
  if (g_marker_path[0] != '\0') {
    const int fd = ::open(g_marker_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::close(fd);
    }
  }
  ::_exit(HostWatchdog::kExitStatus);
}

}  // namespace

HostWatchdog::HostWatchdog(const char* marker_path) {
  if (marker_path != nullptr) {
    std::snprintf(g_marker_path, sizeof g_marker_path, "%s", marker_path);
    caused_last_reset_ = ::access(marker_path, F_OK) == 0;
    ::unlink(marker_path);
  }
}

HostWatchdog::~HostWatchdog() {
  if (started_) {
    ::timer_delete(g_timer);
  }
}

void HostWatchdog::start(std::uint32_t timeout_ms) {
  if (started_) {
    return;  // like the hardware: cannot be stopped or reconfigured once running
  }
  struct sigaction action {};
  action.sa_handler = on_watchdog_expiry;
  ::sigaction(SIGALRM, &action, nullptr);
  sigevent event{};
  event.sigev_notify = SIGEV_SIGNAL;
  event.sigev_signo = SIGALRM;
  if (::timer_create(CLOCK_PROCESS_CPUTIME_ID, &event, &g_timer) != 0) {
    return;
  }
  timeout_ms_ = timeout_ms;
  started_ = true;
  kick();
}

void HostWatchdog::kick() {
  if (!started_) {
    return;
  }
  itimerspec spec{};
  spec.it_value.tv_sec = static_cast<time_t>(timeout_ms_ / 1000U);
  spec.it_value.tv_nsec = static_cast<long>(timeout_ms_ % 1000U) * 1'000'000L;
  ::timer_settime(g_timer, 0, &spec, nullptr);
}

}  // namespace kiwi::board
