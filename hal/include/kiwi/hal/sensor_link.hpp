// Sensors that arrive over a link (a HIL board: samples from a plant over
// CAN): a tick may come without a new sample, and the link has counters of
// its own for the drive's diagnostics. Boards with their sensors on pins
// have no link.
#pragma once

#include <cstdint>

namespace kiwi::hal {

struct SensorLinkCounters {
  std::uint16_t sequence_errors = 0;  // samples lost, repeated, reordered or split
  std::uint16_t received_frames = 0;  // frames the link took off the bus
  std::uint16_t sent_frames = 0;      // answers sent
  std::uint16_t dropped_frames = 0;   // answers the bus could not queue
};

class SensorLink {
 public:
  // Whether the tick running now has a new sample (false: only time moved on).
  [[nodiscard]] virtual bool sample_ready() const = 0;
  [[nodiscard]] virtual SensorLinkCounters counters() const = 0;
  // The node id the drive answers as (a parameter, so it can change).
  virtual void address(std::uint8_t node_id) = 0;

 protected:
  ~SensorLink() = default;
};

}  // namespace kiwi::hal
