// The timeouts of the host's lock-step HIL link (docs/hil.md, "Lock-step"),
// in time each process was awake to see frames (kiwi/board/watched_timeout.hpp).
// One lost frame, either way, must cost the plant's retransmit, not the
// drive's sample timeout: a drive that takes its plant for gone ticks on
// without samples and latches hil_sensor_lost.
#pragma once

#include <cstdint>

namespace kiwi::board::lockstep {

// kiwi-plant sends a sample again after this long without its answer: far
// above the longest scheduling delays seen inside a loaded user-mode-linux
// (~0.3 s), so a retransmit means a lost frame, not a slow process.
inline constexpr std::uint32_t kPlantRetransmitMs = 1000;
// kiwi-fw takes the plant for gone after this long without a sample.
inline constexpr std::uint32_t kDriveSampleTimeoutMs = 1500;
// Either loop passes at least this often; a longer gap between two passes
// (the process or the machine was not running) counts as this much.
inline constexpr std::uint32_t kLongestSleepMs = 100;
inline constexpr std::uint32_t kLongestCountedGapMs = 150;

static_assert(kLongestCountedGapMs >= kLongestSleepMs);
static_assert(kPlantRetransmitMs + kLongestCountedGapMs < kDriveSampleTimeoutMs,
              "a sample lost or unanswered must be sent again before the drive takes the plant for gone");

}  // namespace kiwi::board::lockstep
