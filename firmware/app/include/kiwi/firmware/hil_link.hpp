// The drive's side of a HIL board's sensor link (boards/hil), when its
// sensors arrive over one: the link answers from the drive's node id, and its
// counters join the drive's (its frames with the dispatcher's and the
// sender's, its lost samples and dropped answers with the bad-input
// counters), so the diagnostics see them. Without a link it does nothing.
#pragma once

#include <cstdint>

#include "kiwi/firmware/frame_dispatcher.hpp"
#include "kiwi/firmware/frame_sender.hpp"
#include "kiwi/hal/sensor_link.hpp"

namespace kiwi::firmware {

class HilLink {
 public:
  explicit HilLink(hal::SensorLink* link = nullptr) : link_(link) {}

  [[nodiscard]] bool present() const { return link_ != nullptr; }

  void address(std::uint8_t node_id) {
    if (link_ != nullptr) {
      link_->address(node_id);
    }
  }

  // The CAN poll's: the link's counters since the last poll.
  void poll(BadInputCounters& bad_input, FrameDispatcher& dispatcher, FrameSender& sender) {
    if (link_ != nullptr) {
      take(link_->counters(), bad_input, dispatcher, sender);
    }
  }

  // Adds what the link counted since the last call.
  void take(const hal::SensorLinkCounters& now, BadInputCounters& bad_input, FrameDispatcher& dispatcher,
            FrameSender& sender) {
    bad_input.hil_sequence_error = static_cast<std::uint16_t>(bad_input.hil_sequence_error +
                                                              (now.sequence_errors - seen_.sequence_errors));
    bad_input.tx_dropped =
        static_cast<std::uint16_t>(bad_input.tx_dropped + (now.dropped_frames - seen_.dropped_frames));
    dispatcher.add_received(static_cast<std::uint16_t>(now.received_frames - seen_.received_frames));
    sender.add_sent(static_cast<std::uint16_t>(now.sent_frames - seen_.sent_frames));
    seen_ = now;
  }

 private:
  hal::SensorLink* link_;
  hal::SensorLinkCounters seen_{};
};

}  // namespace kiwi::firmware
