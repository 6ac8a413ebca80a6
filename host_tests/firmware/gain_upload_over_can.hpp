// A gain set as the host uploads it (tools/kiwidrive/kiwidrive/gains.py does
// the same): packed into the payload, sent frame by frame and committed.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "kiwi/control/drive_gains.hpp"
#include "kiwi/firmware/crc32.hpp"
#include "kiwi/firmware/data_frame.hpp"
#include "kiwi/firmware/gain_payload.hpp"
#include "kiwi/firmware/gain_upload.hpp"
#include "kiwi/protocol/frames.hpp"

namespace kiwi::test {

inline void put_u32(std::uint8_t* at, std::uint32_t value) {
  for (int i = 0; i < 4; ++i) {
    at[i] = static_cast<std::uint8_t>(value >> (8 * i));
  }
}

// The payload the host sends for `gains`.
inline firmware::GainPayload payload_of(const control::ControllerGains<float>& gains,
                                        std::uint32_t period_us) {
  firmware::GainPayload payload{};
  payload[0] = firmware::kGainPayloadFormat;
  payload[2] = static_cast<std::uint8_t>(firmware::kGainValueCount & 0xFFU);
  payload[3] = static_cast<std::uint8_t>(firmware::kGainValueCount >> 8U);
  put_u32(&payload[4], period_us);
  put_u32(&payload[8], firmware::kGainLayoutSignature);
  std::size_t at = firmware::kGainPayloadHeaderBytes;
  const auto put_float = [&](float value) {
    std::uint32_t bits = 0;
    std::memcpy(&bits, &value, sizeof bits);
    put_u32(&payload[at], bits);
    at += 4;
  };
  control::visit_fields(gains, [&](const char*, const auto& field) {
    if constexpr (std::is_arithmetic_v<std::remove_cv_t<std::remove_reference_t<decltype(field)>>>) {
      put_float(field);
    } else {
      for (Eigen::Index r = 0; r < field.rows(); ++r) {
        for (Eigen::Index c = 0; c < field.cols(); ++c) {
          put_float(field(r, c));
        }
      }
    }
  });
  return payload;
}

inline std::uint32_t crc_of(const firmware::GainPayload& payload) {
  return firmware::crc32(payload.data(), payload.size());
}

inline protocol::GainUploadRequest request_of(protocol::GainUploadOperation operation, std::uint16_t size = 0,
                                              std::uint32_t crc = 0,
                                              std::uint8_t slot = firmware::GainUpload::kSlot) {
  protocol::GainUploadRequest message;
  message.operation = static_cast<std::uint8_t>(operation);
  message.slot = slot;
  message.size_bytes = size;
  message.crc32 = crc;
  return message;
}

inline protocol::GainUploadData frame_of(const firmware::GainPayload& payload, std::uint16_t index) {
  protocol::GainUploadData message;
  message.frame_index = index;
  std::uint8_t six[firmware::kDataFrameBytes] = {};
  for (std::size_t i = 0;
       i < firmware::kDataFrameBytes && index * firmware::kDataFrameBytes + i < payload.size(); ++i) {
    six[i] = payload[index * firmware::kDataFrameBytes + i];
  }
  firmware::put_data_bytes(message, six);
  return message;
}

inline constexpr auto kPayloadBytes = static_cast<std::uint16_t>(firmware::kGainPayloadBytes);
inline constexpr auto kFrames = static_cast<std::uint16_t>((firmware::kGainPayloadBytes + 5) / 6);

// Begin and every frame, not yet the commit.
template <typename Harness>
void transfer_over_can(Harness& h, const firmware::GainPayload& payload, std::uint32_t crc) {
  h.deliver(
      request_of(protocol::GainUploadOperation::begin, static_cast<std::uint16_t>(payload.size()), crc));
  h.app().poll_can();
  for (std::uint16_t i = 0; i < kFrames; ++i) {
    h.deliver(frame_of(payload, i));
    h.app().poll_can();
  }
}

template <typename Harness>
void upload_over_can(Harness& h, const firmware::GainPayload& payload, std::uint32_t crc) {
  transfer_over_can(h, payload, crc);
  h.deliver(request_of(protocol::GainUploadOperation::commit));
  h.app().poll_can();
  h.app().run_background();  // the main loop writes it
  h.app().poll_can();        // and the CAN poll answers
}

}  // namespace kiwi::test
