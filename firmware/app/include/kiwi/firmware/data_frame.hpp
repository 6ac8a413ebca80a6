// The six payload bytes of a multi-frame transfer's data frame (CaptureData,
// GainUploadData: byte_0 ... byte_5 in protocol.json), into and out of a frame.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace kiwi::firmware {

inline constexpr std::size_t kDataFrameBytes = 6;

template <typename Frame>
void put_data_bytes(Frame& frame, const std::uint8_t* six) {
  frame.byte_0 = six[0];
  frame.byte_1 = six[1];
  frame.byte_2 = six[2];
  frame.byte_3 = six[3];
  frame.byte_4 = six[4];
  frame.byte_5 = six[5];
}

template <typename Frame>
std::array<std::uint8_t, kDataFrameBytes> data_bytes(const Frame& frame) {
  return {frame.byte_0, frame.byte_1, frame.byte_2, frame.byte_3, frame.byte_4, frame.byte_5};
}

}  // namespace kiwi::firmware
