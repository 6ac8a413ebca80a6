// The capture's download over CAN: the header with state, length and CRC,
// the samples by frame index, resuming from any frame, pacing, and bad
// requests counted and ignored.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "app_test_support.hpp"
#include "kiwi/firmware/crc32.hpp"

using kiwi::firmware::CaptureDownload;
using kiwi::firmware::kCaptureHeaderFrames;
using kiwi::test::AppHarness;
namespace protocol = kiwi::protocol;
using Operation = protocol::CaptureOperation;

namespace {

protocol::CaptureRequest request(Operation operation, std::uint8_t capture_id = 0, std::uint16_t first = 0) {
  protocol::CaptureRequest message;
  message.operation = static_cast<std::uint8_t>(operation);
  message.capture_id = capture_id;
  message.first_frame = first;
  return message;
}

struct Header {
  std::uint8_t state = 0;
  bool crc_ready = false;
  std::uint8_t excitation = 0;
  std::uint8_t capture_id = 0;
  std::uint8_t ticks_per_sample = 0;
  std::uint16_t sample_count = 0;
  std::uint32_t crc32 = 0;
};

std::array<std::uint8_t, 6> bytes_of(const protocol::CaptureData& f) {
  return kiwi::firmware::data_bytes(f);
}

}  // namespace

TEST_GROUP(CaptureDownload) {
  AppHarness<> h;

  // The ticks, one CAN poll each, until the CRC over `samples` is ready.
  static int crc_ticks(int samples) {
    constexpr int kPerPoll = static_cast<int>(CaptureDownload::kCrcSamplesPerPoll);
    return (samples + kPerPoll - 1) / kPerPoll;
  }

  // Records `samples` ticks with sensor values that differ per tick.
  void record(int samples) {
    CHECK_TRUE(h.app().capture().start(1));
    for (int k = 0; k < samples; ++k) {
      h.fake.encoders.advance({k, -k, 2 * k});
      h.fake.analog.sample().motor_current_a = {0.001F * static_cast<float>(k), -0.5F, 0.25F};
      h.app().on_tick();
    }
    h.app().capture().finish();
  }

  void deliver(const protocol::CaptureRequest& message) {
    h.deliver(message);
  }

  // Polls until no CaptureData comes any more; the frames in the order sent.
  std::vector<protocol::CaptureData> collect(int max_polls = 1000) {
    std::vector<protocol::CaptureData> frames;
    for (int i = 0; i < max_polls; ++i) {
      h.fake.can.sent().clear();
      h.app().poll_can();
      bool any = false;
      for (const auto& frame : h.fake.can.sent()) {
        protocol::CaptureData data;
        if (frame.id == protocol::CaptureData::kBaseId + 1 &&
            protocol::decode(frame, data) == protocol::DecodeStatus::ok) {
          frames.push_back(data);
          any = true;
        }
      }
      if (!any) {
        break;
      }
    }
    return frames;
  }

  // The last header among frames (frames 0 and 1 in a row).
  static bool last_header(const std::vector<protocol::CaptureData>& frames, Header& header) {
    for (std::size_t i = frames.size(); i-- > 1;) {
      if (frames[i].frame_index == 1 && frames[i - 1].frame_index == 0) {
        const auto a = bytes_of(frames[i - 1]);
        const auto b = bytes_of(frames[i]);
        header.state = a[0];
        header.crc_ready = a[1] != 0;
        header.excitation = a[2];
        header.capture_id = a[3];
        header.ticks_per_sample = a[4];
        header.sample_count = static_cast<std::uint16_t>(b[0] | (b[1] << 8));
        header.crc32 = static_cast<std::uint32_t>(b[2]) | (static_cast<std::uint32_t>(b[3]) << 8U) |
                       (static_cast<std::uint32_t>(b[4]) << 16U) | (static_cast<std::uint32_t>(b[5]) << 24U);
        return true;
      }
    }
    return false;
  }

  Header status() {
    deliver(request(Operation::status));
    Header header;
    CHECK_TEXT(last_header(collect(), header), "no header");
    return header;
  }

  std::vector<std::uint8_t> expected_bytes() {
    std::vector<std::uint8_t> bytes;
    for (std::size_t k = 0; k < h.app().capture().count(); ++k) {
      const auto sample = kiwi::firmware::capture_bytes(h.app().capture().sample(k));
      bytes.insert(bytes.end(), sample.begin(), sample.end());
    }
    return bytes;
  }

  // Places sample frames into an image of the samples.
  static void place(const std::vector<protocol::CaptureData>& frames, std::vector<std::uint8_t>& bytes) {
    for (const auto& f : frames) {
      if (f.frame_index < kCaptureHeaderFrames) {
        continue;
      }
      const auto six = bytes_of(f);
      for (std::size_t i = 0; i < 6; ++i) {
        bytes[(f.frame_index - kCaptureHeaderFrames) * 6U + i] = six[i];
      }
    }
  }
};

TEST(CaptureDownload, TheHeaderReportsTheCaptureItsLengthAndCrc) {
  record(50);
  h.tick(crc_ticks(50));  // the CRC follows a few samples per poll
  const Header s = status();
  LONGS_EQUAL(static_cast<int>(kiwi::firmware::CaptureRecorder::State::complete), s.state);
  CHECK_TRUE(s.crc_ready);
  LONGS_EQUAL(1, s.capture_id);
  LONGS_EQUAL(1, s.ticks_per_sample);
  LONGS_EQUAL(50, s.sample_count);
  const auto bytes = expected_bytes();
  UNSIGNED_LONGS_EQUAL(kiwi::firmware::crc32(bytes.data(), bytes.size()), s.crc32);
}

TEST(CaptureDownload, TheNibbleCrcIsTheBitwiseCrc) {
  std::array<std::uint8_t, 37> bytes{};
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    bytes[i] = static_cast<std::uint8_t>(i * 37U + 11U);
  }
  UNSIGNED_LONGS_EQUAL(kiwi::firmware::crc32(bytes.data(), bytes.size()),
                       kiwi::firmware::crc32_update_by_nibble(0, bytes.data(), bytes.size()));
  // Chained over two parts as the download computes it.
  const std::uint32_t first = kiwi::firmware::crc32_update_by_nibble(0, bytes.data(), 18);
  UNSIGNED_LONGS_EQUAL(kiwi::firmware::crc32(bytes.data(), bytes.size()),
                       kiwi::firmware::crc32_update_by_nibble(first, bytes.data() + 18, bytes.size() - 18));
}

TEST(CaptureDownload, AReadSendsEverySampleFrameAFewPerPoll) {
  record(10);
  h.tick(crc_ticks(10));
  collect();  // the header the completion sent
  deliver(request(Operation::read, 1, kCaptureHeaderFrames));
  h.fake.can.sent().clear();
  h.app().poll_can();
  LONGS_EQUAL(CaptureDownload::kDataFramesPerPoll, h.count_sent<protocol::CaptureData>());
  const auto frames = collect();
  LONGS_EQUAL(30 - CaptureDownload::kDataFramesPerPoll, frames.size());
  LONGS_EQUAL(kCaptureHeaderFrames + 29, frames.back().frame_index);
}

TEST(CaptureDownload, AReadSendsOneWindowOfFrames) {
  record(100);
  h.tick(crc_ticks(100));
  collect();
  deliver(request(Operation::read, 1, kCaptureHeaderFrames));
  const auto window = collect();
  LONGS_EQUAL(CaptureDownload::kReadWindowFrames, window.size());
  deliver(request(Operation::read, 1, static_cast<std::uint16_t>(window.back().frame_index + 1)));
  const auto next = collect();
  LONGS_EQUAL(CaptureDownload::kReadWindowFrames, next.size());
  LONGS_EQUAL(window.back().frame_index + 1, next.front().frame_index);
}

TEST(CaptureDownload, AHostResumesFromTheFirstFrameItMissed) {
  record(10);
  h.tick(crc_ticks(10));
  collect();
  deliver(request(Operation::read, 1, kCaptureHeaderFrames));
  auto first = collect();
  first.erase(first.begin() + 7, first.end());  // lost from the eighth on
  deliver(request(Operation::read, 1, static_cast<std::uint16_t>(kCaptureHeaderFrames + 7)));
  const auto rest = collect();
  LONGS_EQUAL(kCaptureHeaderFrames + 7, rest.front().frame_index);
  LONGS_EQUAL(23, rest.size());
  std::vector<std::uint8_t> bytes(30 * 6);
  place(first, bytes);
  place(rest, bytes);
  CHECK(bytes == expected_bytes());
  LONGS_EQUAL(0, h.app().bad_input().total());
}

TEST(CaptureDownload, AFullTransmitQueueDelaysFramesAndDropsNone) {
  record(4);
  h.tick(crc_ticks(4));
  collect();
  const std::uint16_t dropped_before = h.app().bad_input().tx_dropped;
  h.fake.can.refuse_sends(true);  // the queue is full
  deliver(request(Operation::read, 1, 0));
  h.fake.can.sent().clear();
  h.app().poll_can();
  LONGS_EQUAL(0, h.count_sent<protocol::CaptureData>());
  h.fake.can.refuse_sends(false);
  const auto frames = collect();
  LONGS_EQUAL(kCaptureHeaderFrames + 12, frames.size());
  LONGS_EQUAL(0, frames.front().frame_index);
  LONGS_EQUAL(dropped_before, h.app().bad_input().tx_dropped);
}

TEST(CaptureDownload, BadRequestsAreCountedAndIgnored) {
  deliver(request(Operation::read, 0, 0));  // nothing recorded yet
  h.app().poll_can();
  LONGS_EQUAL(1, h.app().bad_input().wrong_state);
  record(4);
  h.tick(crc_ticks(4));
  collect();
  deliver(request(Operation::read, 2, 0));  // another capture
  h.app().poll_can();
  LONGS_EQUAL(2, h.app().bad_input().wrong_state);
  deliver(request(Operation::read, 1, 14));  // beyond its 2 + 12 frames
  h.app().poll_can();
  LONGS_EQUAL(1, h.app().bad_input().out_of_range);
  h.deliver_raw(protocol::CaptureRequest::kBaseId + 1, 3);  // wrong length
  h.app().poll_can();
  LONGS_EQUAL(1, h.app().bad_input().wrong_length);
  h.deliver_raw(protocol::CaptureRequest::kBaseId + 1, 8, 0x07);  // operation 7: out of range
  h.app().poll_can();
  LONGS_EQUAL(2, h.app().bad_input().out_of_range);
  CHECK_TRUE(collect().empty());
}

TEST(CaptureDownload, ANewRecordingEndsTheDownloadOfTheOldOne) {
  record(10);
  h.tick(crc_ticks(10));
  collect();
  deliver(request(Operation::read, 1, 0));
  h.app().poll_can();
  record(10);
  for (const auto& f : collect()) {
    CHECK(f.frame_index < kCaptureHeaderFrames);  // only headers of the new capture
  }
  LONGS_EQUAL(2, status().capture_id);
}

TEST(CaptureDownload, TheHeaderIsSentWhenRecordingStartsAndWhenTheCrcIsReady) {
  CHECK_TRUE(h.app().capture().start(1));
  Header s;
  h.app().on_tick();
  std::vector<protocol::CaptureData> frames = collect();
  CHECK_TRUE(last_header(frames, s));
  LONGS_EQUAL(static_cast<int>(kiwi::firmware::CaptureRecorder::State::recording), s.state);
  for (int i = 0; i < 3; ++i) {
    h.app().on_tick();
  }
  h.app().capture().finish();
  frames = collect();
  CHECK_TRUE(last_header(frames, s));
  LONGS_EQUAL(static_cast<int>(kiwi::firmware::CaptureRecorder::State::complete), s.state);
  CHECK_TRUE(s.crc_ready);
  LONGS_EQUAL(4, s.sample_count);
}
