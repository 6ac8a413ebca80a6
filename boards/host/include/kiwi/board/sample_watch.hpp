// When is a lock-step drive's plant gone? After `timeout` of time this process
// was awake to see samples and saw none. A gap between two passes of the
// drive's loop longer than it ever sleeps means the process, or the whole
// machine (user-mode-linux descheduled by its host), was not running; the
// plant was not running then either, so such a gap counts only as the
// longest sleep.
#pragma once

#include <algorithm>
#include <cstdint>

namespace kiwi::board {

class SampleWatch {
 public:
  // timeout_ns 0: the plant is never taken for gone.
  SampleWatch(std::uint64_t timeout_ns, std::uint64_t longest_sleep_ns, std::uint64_t now_ns)
      : timeout_ns_(timeout_ns), longest_sleep_ns_(longest_sleep_ns), last_pass_ns_(now_ns) {}

  void sample_seen(std::uint64_t now_ns) {
    have_sample_ = true;
    watched_without_sample_ns_ = 0;
    last_pass_ns_ = now_ns;
  }

  // One pass of the loop; true once the plant counts as gone (until the next sample).
  bool plant_gone(std::uint64_t now_ns) {
    watched_without_sample_ns_ += std::min(now_ns - last_pass_ns_, longest_sleep_ns_);
    last_pass_ns_ = now_ns;
    return timeout_ns_ > 0 && have_sample_ && watched_without_sample_ns_ >= timeout_ns_;
  }

 private:
  std::uint64_t timeout_ns_;
  std::uint64_t longest_sleep_ns_;
  std::uint64_t last_pass_ns_;
  std::uint64_t watched_without_sample_ns_ = 0;
  bool have_sample_ = false;
};

}  // namespace kiwi::board
