// Wiring faults a real robot can have, for kiwi-plant to misbehave like one.
// Channels are the drive's bridge + current sense + encoder input, 0-based;
// wheels follow the geometry's numbering.
#pragma once

#include <array>
#include <cstddef>

namespace kiwi::hil {

struct WiringFaults {
  std::array<bool, 3> motor_reversed{};    // channel's motor leads swapped
  std::array<bool, 3> encoder_reversed{};  // encoder input counts backwards (A and B swapped)
  std::array<bool, 3> dead_encoder{};      // encoder input never counts
  std::array<bool, 3> open_lead{};         // channel's motor not connected
  // Which wheel's motor channel c's bridge drives: {0, 1, 2} when wired right;
  // two entries exchanged when two motor cables are swapped.
  std::array<std::size_t, 3> motor_of_channel{0, 1, 2};

  [[nodiscard]] bool any() const {
    for (std::size_t c = 0; c < 3; ++c) {
      if (motor_reversed[c] || encoder_reversed[c] || dead_encoder[c] || open_lead[c] ||
          motor_of_channel[c] != c) {
        return true;
      }
    }
    return false;
  }
};

}  // namespace kiwi::hil
