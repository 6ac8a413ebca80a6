// The drive's way out to the bus: encodes a message from this drive's node
// id and counts what was sent and what the bus could not queue.
#pragma once

#include <cstdint>

#include "kiwi/hal/can.hpp"
#include "kiwi/protocol/codec.hpp"
#include "kiwi/protocol/frames.hpp"

namespace kiwi::firmware {

// Bad-input counters, wrapping at 2^16 like their CAN signals.
struct BadInputCounters {
  std::uint16_t wrong_length = 0;
  std::uint16_t unknown_id = 0;
  std::uint16_t out_of_range = 0;
  std::uint16_t other_node = 0;
  std::uint16_t stale_alive = 0;
  std::uint16_t wrong_state = 0;
  std::uint16_t hil_sequence_error = 0;
  std::uint16_t tx_dropped = 0;

  [[nodiscard]] std::uint16_t total() const {
    return static_cast<std::uint16_t>(wrong_length + unknown_id + out_of_range + other_node + stale_alive +
                                      wrong_state + hil_sequence_error + tx_dropped);
  }
};

inline void count(std::uint16_t& counter) {
  counter = static_cast<std::uint16_t>(counter + 1U);
}

class FrameSender {
 public:
  FrameSender(hal::CanBus& can, BadInputCounters& bad_input) : can_(can), bad_input_(bad_input) {}

  void address(std::uint8_t node_id) { node_id_ = node_id; }
  [[nodiscard]] std::uint8_t node_id() const { return node_id_; }
  [[nodiscard]] std::uint16_t sent_frames() const { return sent_frames_; }
  // Frames a sensor link sent on the drive's behalf.
  void add_sent(std::uint16_t frames) { sent_frames_ = static_cast<std::uint16_t>(sent_frames_ + frames); }

  // Sends now or not at all, without counting a full queue as a drop: for
  // bulk frames that wait for room (the capture download).
  template <typename Message>
  bool try_send(const Message& message) {
    hal::CanFrame frame;
    protocol::encode(message, node_id_, frame);
    if (!can_.send(frame)) {
      return false;
    }
    sent_frames_ = static_cast<std::uint16_t>(sent_frames_ + 1U);
    return true;
  }

  template <typename Message>
  void send(const Message& message) {
    hal::CanFrame frame;
    protocol::encode(message, node_id_, frame);  // saturates what does not fit
    if (can_.send(frame)) {
      sent_frames_ = static_cast<std::uint16_t>(sent_frames_ + 1U);
    } else {
      count(bad_input_.tx_dropped);
    }
  }

 private:
  hal::CanBus& can_;
  BadInputCounters& bad_input_;
  std::uint8_t node_id_ = protocol::kDefaultNodeId;
  std::uint16_t sent_frames_ = 0;
};

}  // namespace kiwi::firmware
