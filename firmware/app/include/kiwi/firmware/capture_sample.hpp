// One sample of the drive-side capture, the record ident/capture.hpp reads:
// per sample the voltage applied from its tick on, the motor current measured
// at its tick (the mean over the sample's ticks when decimated) and the
// encoder increment counted since the sample before, all in the motor's and
// wheel's direction (the channel wiring applied). Fixed-point, 18 bytes, so a
// board holds thousands of them and the CAN download sends three frames of
// six bytes per sample.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "kiwi/firmware/data_frame.hpp"

namespace kiwi::firmware {

struct CaptureSample {
  std::array<std::int16_t, 3> voltage_mv{};
  std::array<std::int16_t, 3> current_ma{};
  std::array<std::int16_t, 3> encoder_increment{};
};

inline constexpr std::size_t kCaptureSampleBytes = 18;
inline constexpr std::size_t kCaptureFrameBytes = kDataFrameBytes;  // payload of one CaptureData frame
inline constexpr std::size_t kCaptureFramesPerSample = kCaptureSampleBytes / kCaptureFrameBytes;
static_assert(kCaptureFramesPerSample * kCaptureFrameBytes == kCaptureSampleBytes);

// A physical value in thousandths, saturated to the int16 range (a capture
// keeps its length; saturation shows as a flat top the host refuses).
inline std::int16_t milli_of(float value) {
  if (!std::isfinite(value)) {
    return 0;
  }
  const float milli = value * 1000.0F;
  if (milli >= 32767.0F) {
    return 32767;
  }
  if (milli <= -32768.0F) {
    return -32768;
  }
  // Half away from zero, as lround, without its library call in the tick.
  return static_cast<std::int16_t>(milli >= 0.0F ? milli + 0.5F : milli - 0.5F);
}

// The sample's bytes on the wire: the nine values little-endian in the order
// voltage 1..3, current 1..3, increment 1..3.
inline std::array<std::uint8_t, kCaptureSampleBytes> capture_bytes(const CaptureSample& sample) {
  std::array<std::uint8_t, kCaptureSampleBytes> bytes{};
  std::size_t at = 0;
  for (const auto* values : {&sample.voltage_mv, &sample.current_ma, &sample.encoder_increment}) {
    for (const std::int16_t value : *values) {
      const auto raw = static_cast<std::uint16_t>(value);
      bytes[at++] = static_cast<std::uint8_t>(raw & 0xFFU);
      bytes[at++] = static_cast<std::uint8_t>(raw >> 8U);
    }
  }
  return bytes;
}

}  // namespace kiwi::firmware
