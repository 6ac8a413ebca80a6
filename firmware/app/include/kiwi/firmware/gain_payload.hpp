// The payload of a gain set uploaded over CAN (format 2), little-endian:
//   0 format (u16) = 2     2 value count (u16)     4 control period in µs (u32)
//   8 layout signature (u32) of the (name, size) list of visit_fields()
//  12 value count x f32: ControllerGains packed in visit_fields() order,
//     matrices row-major (the order of a gain file)
// The drive runs it only when it fits the drive: the format, the size, the
// count and the layout it knows, finite values, and the period of its own tick.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <type_traits>

#include "kiwi/control/drive_gains.hpp"
#include "kiwi/protocol/frames.hpp"
#include "kiwi/protocol/layout_signature.hpp"

namespace kiwi::firmware {

inline constexpr std::uint16_t kGainPayloadFormat = 2;
// control::packed_gain_count(), as a constant for the buffers (a unit test
// holds the two together).
inline constexpr std::size_t kGainValueCount = 273;
inline constexpr std::size_t kGainPayloadHeaderBytes = 12;
inline constexpr std::size_t kGainPayloadBytes = kGainPayloadHeaderBytes + 4 * kGainValueCount;
// The values of pi.ts_s and mimo.ts_s (the first of each controller's gains).
inline constexpr std::size_t kMimoPeriodValueIndex = 0;
inline constexpr std::size_t kPiPeriodValueIndex = 239;

using GainPayload = std::array<std::uint8_t, kGainPayloadBytes>;

namespace gain_payload_detail {

// visit_fields() only names the fields of the gains it walks, so they need
// not be constructed (Eigen's matrices cannot be in a constant expression).
constexpr std::uint32_t layout_signature() {
  std::allocator<control::ControllerGains<float>> storage;
  control::ControllerGains<float>* gains = storage.allocate(1);
  protocol::LayoutSignature signature;
  control::visit_fields(*gains, [&signature](const char* name, const auto& field) {
    signature.add(name, control::detail::field_size(field));
  });
  storage.deallocate(gains, 1);
  return signature.value();
}

inline std::uint32_t u32_at(const std::uint8_t* at) {
  return static_cast<std::uint32_t>(at[0]) | (static_cast<std::uint32_t>(at[1]) << 8U) |
         (static_cast<std::uint32_t>(at[2]) << 16U) | (static_cast<std::uint32_t>(at[3]) << 24U);
}

inline float f32_at(const std::uint8_t* at) {
  const std::uint32_t bits = u32_at(at);
  float value = 0.0F;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

}  // namespace gain_payload_detail

// Identifies the order, names and sizes of the payload's values: a set
// packed for another visit_fields() is refused, also when stored before a
// firmware update.
inline constexpr std::uint32_t kGainLayoutSignature = gain_payload_detail::layout_signature();

// Why a payload of `size` bytes does not fit a drive ticking every
// tick_period_us (none: it does). The CRC is the transfer's to check.
inline protocol::GainUploadReason check_gain_payload(const std::uint8_t* bytes, std::size_t size,
                                                     std::uint32_t tick_period_us) {
  using gain_payload_detail::f32_at;
  using protocol::GainUploadReason;
  if (size < kGainPayloadHeaderBytes) {
    return GainUploadReason::size;
  }
  if ((bytes[0] | (bytes[1] << 8U)) != kGainPayloadFormat) {
    return GainUploadReason::format_version;
  }
  if ((bytes[2] | (bytes[3] << 8U)) != static_cast<int>(kGainValueCount)) {
    return GainUploadReason::dimensions;
  }
  if (size != kGainPayloadBytes) {
    return GainUploadReason::size;
  }
  if (gain_payload_detail::u32_at(&bytes[8]) != kGainLayoutSignature) {
    return GainUploadReason::layout;
  }
  for (std::size_t i = 0; i < kGainValueCount; ++i) {
    if (!std::isfinite(f32_at(&bytes[kGainPayloadHeaderBytes + 4 * i]))) {
      return GainUploadReason::not_finite;
    }
  }
  // Both controllers' sample time (the first value of each) must be the tick's.
  const float tick_s = static_cast<float>(tick_period_us) * 1e-6F;
  const float mimo_ts_s = f32_at(&bytes[kGainPayloadHeaderBytes + 4 * kMimoPeriodValueIndex]);
  const float pi_ts_s = f32_at(&bytes[kGainPayloadHeaderBytes + 4 * kPiPeriodValueIndex]);
  const float tolerance_s = 1e-4F * tick_s;  // float rounding, far below one µs of period
  const bool period_matches = gain_payload_detail::u32_at(&bytes[4]) == tick_period_us &&
                              std::fabs(mimo_ts_s - tick_s) <= tolerance_s &&
                              std::fabs(pi_ts_s - tick_s) <= tolerance_s;
  return period_matches ? GainUploadReason::none : GainUploadReason::rate_mismatch;
}

// Why gains that check_gain_payload() accepted do not fit the drive's
// parameters (none: they do). The controller clamps its drive voltage to
// R·current_limit_a and its references to its own limits, so each must be
// positive and the current limit inside the over-current trip, or an upload
// would take the controller's own clamps away. (The motion command clamps
// wheel speeds to the parameter's limit whatever the gains say.)
template <typename Scalar>
protocol::GainUploadReason check_gain_limits(const control::ControllerGains<Scalar>& gains,
                                             float over_current_a) {
  const auto fits = [over_current_a](const auto& set) {
    return set.current_limit_a > Scalar(0) && static_cast<float>(set.current_limit_a) <= over_current_a &&
           set.resistance_ohm.minCoeff() > Scalar(0) && set.wheel_speed_limit_rad_s > Scalar(0) &&
           set.twist_accel_limit > Scalar(0) && set.twist_jerk_limit > Scalar(0);
  };
  const bool fit = fits(gains.mimo) && fits(gains.pi) && gains.mimo.integrator_limit_rad > Scalar(0);
  return fit ? protocol::GainUploadReason::none : protocol::GainUploadReason::out_of_limits;
}

// The gains of a payload that check_gain_payload() accepted.
template <typename Scalar>
control::ControllerGains<Scalar> decode_gain_payload(const GainPayload& payload) {
  control::ControllerGains<Scalar> gains;
  std::size_t at = kGainPayloadHeaderBytes;
  control::visit_fields(gains, [&](const char*, auto& field) {
    if constexpr (std::is_arithmetic_v<std::remove_reference_t<decltype(field)>>) {
      field = static_cast<Scalar>(gain_payload_detail::f32_at(&payload[at]));
      at += 4;
    } else {
      for (Eigen::Index r = 0; r < field.rows(); ++r) {
        for (Eigen::Index c = 0; c < field.cols(); ++c) {
          field(r, c) = static_cast<Scalar>(gain_payload_detail::f32_at(&payload[at]));
          at += 4;
        }
      }
    }
  });
  return gains;
}

}  // namespace kiwi::firmware
