// A timeout in time this process was awake to see what it waits for. A gap
// between two passes of the waiting loop longer than the loop ever sleeps
// means the process, or the whole machine (user-mode-linux descheduled by its
// host), was not running; the other end was not running then either, so such
// a gap counts only as the longest sleep. Both ends of the lock-step HIL link
// use it: kiwi-fw to take the plant for gone, kiwi-plant to retransmit.
#pragma once

#include <algorithm>
#include <cstdint>

namespace kiwi::board {

class WatchedTimeout {
 public:
  // timeout_ns 0: never expires. It is disarmed until the first restart().
  WatchedTimeout(std::uint64_t timeout_ns, std::uint64_t longest_sleep_ns, std::uint64_t now_ns)
      : timeout_ns_(timeout_ns), longest_sleep_ns_(longest_sleep_ns), last_pass_ns_(now_ns) {}

  // What was waited for arrived (or was sent): the count starts again.
  void restart(std::uint64_t now_ns) {
    armed_ = true;
    watched_ns_ = 0;
    last_pass_ns_ = now_ns;
  }

  // One pass of the waiting loop; true once the timeout has run out (until the next restart).
  bool expired(std::uint64_t now_ns) {
    watched_ns_ += std::min(now_ns - last_pass_ns_, longest_sleep_ns_);
    last_pass_ns_ = now_ns;
    return timeout_ns_ > 0 && armed_ && watched_ns_ >= timeout_ns_;
  }

 private:
  std::uint64_t timeout_ns_;
  std::uint64_t longest_sleep_ns_;
  std::uint64_t last_pass_ns_;
  std::uint64_t watched_ns_ = 0;
  bool armed_ = false;
};

}  // namespace kiwi::board
