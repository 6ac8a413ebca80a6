// A HIL board's sensor-link counters joined to the drive's: the link's frames
// count with the dispatcher's and the sender's, its lost samples and dropped
// answers with the bad-input counters, so the diagnostics see them.
#pragma once

#include <cstdint>

#include "kiwi/firmware/frame_dispatcher.hpp"
#include "kiwi/firmware/frame_sender.hpp"
#include "kiwi/hal/sensor_link.hpp"

namespace kiwi::firmware {

class LinkCounters {
 public:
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
  hal::SensorLinkCounters seen_{};
};

}  // namespace kiwi::firmware
