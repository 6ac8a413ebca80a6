// A HIL board's link counters joined to the drive's: each call adds only what
// the link counted since the last one, across the link's 16-bit wrap.
#include <cstdint>

#include "fake_hal.hpp"
#include "kiwi/firmware/hil_link.hpp"

// CppUTest last: it redefines new.
#include "CppUTest/TestHarness.h"

using kiwi::firmware::BadInputCounters;
using kiwi::hal::SensorLinkCounters;

TEST_GROUP(HilLink) {
  kiwi::fakes::FakeCan can;
  BadInputCounters bad_input;
  kiwi::firmware::FrameDispatcher dispatcher{can, bad_input};
  kiwi::firmware::FrameSender sender{can, bad_input};
  kiwi::firmware::HilLink link;
};

TEST(HilLink, TheFirstCallAddsEverythingTheLinkCounted) {
  link.take(SensorLinkCounters{2, 100, 98, 1}, bad_input, dispatcher, sender);
  LONGS_EQUAL(2, bad_input.hil_sequence_error);
  LONGS_EQUAL(1, bad_input.tx_dropped);
  LONGS_EQUAL(100, dispatcher.received_frames());
  LONGS_EQUAL(98, sender.sent_frames());
}

TEST(HilLink, ALaterCallAddsOnlyTheDifference) {
  dispatcher.add_received(5);  // frames the dispatcher took itself
  link.take(SensorLinkCounters{2, 100, 98, 1}, bad_input, dispatcher, sender);
  link.take(SensorLinkCounters{3, 130, 126, 1}, bad_input, dispatcher, sender);
  LONGS_EQUAL(3, bad_input.hil_sequence_error);
  LONGS_EQUAL(1, bad_input.tx_dropped);
  LONGS_EQUAL(135, dispatcher.received_frames());
  LONGS_EQUAL(126, sender.sent_frames());
}

TEST(HilLink, TheLinksWrapIsNotACountOfSixtyFiveThousandFrames) {
  link.take(SensorLinkCounters{0, 65530, 0, 0}, bad_input, dispatcher, sender);
  link.take(SensorLinkCounters{0, 4, 0, 0}, bad_input, dispatcher, sender);  // 10 more, wrapped
  LONGS_EQUAL(static_cast<std::uint16_t>(65530 + 10), dispatcher.received_frames());
}
