// Bit-level codec for the kiwidrive CAN frames. The per-message signal tables
// are generated from protocol.json (kiwi/protocol/frames.hpp); this file holds
// the generic packing that the generated tables drive, so the DBC written from
// the same tables and the firmware cannot disagree about a layout.
#pragma once

#include <array>
#include <bit>
#include <cstdint>
#include <type_traits>

#include "kiwi/hal/can.hpp"

namespace kiwi::protocol {

// One signal: little-endian (Intel) bit field, physical = raw * factor + offset.
// factor must be a normal float; the constructor derives what the encoder's
// integer rounding needs from it, at compile time for the generated tables.
struct SignalSpec {
  constexpr SignalSpec(const char* signal_name, std::uint8_t start, std::uint8_t length, bool is_signed_raw,
                       float scale, float physical_offset, std::int64_t lowest_raw, std::int64_t highest_raw)
      : name(signal_name),
        start_bit(start),
        bit_length(length),
        is_signed(is_signed_raw),
        factor_negative(std::bit_cast<std::uint32_t>(scale) >> 31U != 0U),
        has_offset((std::bit_cast<std::uint32_t>(physical_offset) & 0x7FFFFFFFU) != 0U),
        factor(scale),
        offset(physical_offset),
        raw_min(lowest_raw),
        raw_max(highest_raw),
        factor_mantissa((std::bit_cast<std::uint32_t>(scale) & 0x007FFFFFU) | 0x00800000U),
        factor_exponent(static_cast<std::int32_t>((std::bit_cast<std::uint32_t>(scale) >> 23U) & 0xFFU) -
                        150),
        lowest_steps_key(float_order_key(static_cast<float>(lowest_raw) - 0.5F)),
        highest_steps_key(float_order_key(static_cast<float>(highest_raw) + 0.5F)) {}

  // A float's bits as an integer that orders like the float (NaN aside).
  static constexpr std::int32_t float_order_key(float value) {
    const auto bits = std::bit_cast<std::uint32_t>(value);
    return std::bit_cast<std::int32_t>((bits >> 31U) != 0U ? bits ^ 0x7FFFFFFFU : bits);
  }

  const char* name;
  std::uint8_t start_bit;
  std::uint8_t bit_length;
  bool is_signed;
  bool factor_negative;  // derived (the sign of factor, whether offset is nonzero)
  bool has_offset;
  float factor;
  float offset;
  std::int64_t raw_min;  // decode rejects raw values outside [raw_min, raw_max]
  std::int64_t raw_max;
  // Derived: |factor| = factor_mantissa * 2^factor_exponent, and the encoder's
  // saturation thresholds raw_min - 0.5 and raw_max + 0.5 (as floats) in
  // float_order_key form.
  std::uint32_t factor_mantissa;
  std::int32_t factor_exponent;
  std::int32_t lowest_steps_key;
  std::int32_t highest_steps_key;
};

enum class DecodeStatus : std::uint8_t { ok, wrong_length, out_of_range };

using Payload = std::array<std::uint8_t, 8>;

// Little-endian (Intel) signals, a byte (or the part of one the signal
// covers) at a time: bit start_bit + i of the payload is bit i of the raw value.
constexpr void put_raw(Payload& data, const SignalSpec& spec, std::int64_t raw) {
  auto bits = static_cast<std::uint64_t>(raw);
  unsigned bit = spec.start_bit;
  for (unsigned left = spec.bit_length; left > 0U;) {
    const unsigned offset = bit % 8U;
    const unsigned take = 8U - offset < left ? 8U - offset : left;
    const auto mask = static_cast<std::uint8_t>(((1U << take) - 1U) << offset);
    const auto part = static_cast<std::uint8_t>((static_cast<unsigned>(bits & 0xFFU) << offset) & mask);
    data[bit / 8U] = static_cast<std::uint8_t>((data[bit / 8U] & ~mask) | part);
    bits >>= take;
    bit += take;
    left -= take;
  }
}

constexpr std::int64_t get_raw(const Payload& data, const SignalSpec& spec) {
  std::uint64_t bits = 0;
  unsigned bit = spec.start_bit;
  for (unsigned done = 0; done < spec.bit_length;) {
    const unsigned offset = bit % 8U;
    const unsigned left = spec.bit_length - done;
    const unsigned take = 8U - offset < left ? 8U - offset : left;
    const unsigned part = (static_cast<unsigned>(data[bit / 8U]) >> offset) & ((1U << take) - 1U);
    bits |= static_cast<std::uint64_t>(part) << done;
    bit += take;
    done += take;
  }
  // The width guard keeps both shifts defined whatever the table says.
  if (spec.is_signed && spec.bit_length > 0U && spec.bit_length < 64U &&
      ((bits >> (spec.bit_length - 1U)) & 1U) != 0U) {
    bits |= ~std::uint64_t{0} << spec.bit_length;  // sign-extend
  }
  return static_cast<std::int64_t>(bits);
}

// (value - offset) / factor as a float, in integers: sign, mantissa and
// exponent, |steps| = mantissa * 2^exponent with mantissa in [2^23, 2^24), or
// mantissa 0 when |steps| < 0.5. Rounded to nearest even as the float
// division rounds, so lround() of it is the float code's result bit for bit;
// one hardware division per 8 quotient bits instead of a soft-float division
// on a core without an FPU.
struct Steps {
  bool negative;
  bool infinite;
  std::uint32_t mantissa;
  std::int32_t exponent;
};

inline Steps steps_of(const SignalSpec& spec, float shifted) {
  const auto bits = std::bit_cast<std::uint32_t>(shifted);
  const bool negative = ((bits >> 31U) != 0U) != spec.factor_negative;
  const std::uint32_t biased = (bits >> 23U) & 0xFFU;
  std::uint32_t mantissa = bits & 0x007FFFFFU;
  if (biased == 0xFFU) {
    return {negative, true, 0, 0};  // value - offset overflowed
  }
  std::int32_t exponent = static_cast<std::int32_t>(biased) - 150;
  if (biased == 0U) {
    if (mantissa == 0U) {
      return {negative, false, 0, 0};
    }
    const int shift = std::countl_zero(mantissa) - 8;  // subnormal: normalise
    mantissa <<= static_cast<unsigned>(shift);
    exponent = -149 - shift;
  } else {
    mantissa |= 0x00800000U;
  }
  // quotient = floor(mantissa * 2^26 / factor_mantissa), in [2^25, 2^27):
  // 24 bits, the round bit and at least one sticky bit, and the remainder.
  const std::uint32_t divisor = spec.factor_mantissa;
  std::uint32_t quotient = mantissa >= divisor ? 1U : 0U;
  std::uint32_t remainder = mantissa - quotient * divisor;
  for (const unsigned digits : {8U, 8U, 8U, 2U}) {
    const std::uint32_t dividend = remainder << digits;  // remainder < 2^24
    const std::uint32_t digit = dividend / divisor;
    remainder = dividend - digit * divisor;
    quotient = (quotient << digits) | digit;
  }
  const unsigned extra = quotient >= (1U << 26U) ? 3U : 2U;
  std::uint32_t rounded = quotient >> extra;
  const bool round_bit = ((quotient >> (extra - 1U)) & 1U) != 0U;
  const bool sticky = (quotient & ((1U << (extra - 1U)) - 1U)) != 0U || remainder != 0U;
  std::int32_t result_exponent = exponent - spec.factor_exponent - 26 + static_cast<std::int32_t>(extra);
  if (round_bit && (sticky || (rounded & 1U) != 0U)) {
    ++rounded;
    if (rounded == (1U << 24U)) {
      rounded = 1U << 23U;
      ++result_exponent;
    }
  }
  if (result_exponent <= -25) {
    return {negative, false, 0, 0};  // below 0.5 (the float may be subnormal there)
  }
  if (result_exponent + 150 >= 0xFF) {
    return {negative, true, 0, 0};  // the float division overflows
  }
  return {negative, false, rounded, result_exponent};
}

// Physical value to raw: rounded to the nearest step, saturated at the valid
// range. Returns false when the value had to be saturated or was not finite
// (non-finite values encode as the raw value closest to zero). The result is
// that of lround((value - offset) / factor) in float arithmetic, computed in
// integers (steps_of).
inline bool physical_to_raw(const SignalSpec& spec, float value, std::int64_t& raw) {
  if ((std::bit_cast<std::uint32_t>(value) & 0x7F800000U) == 0x7F800000U) {
    raw = spec.raw_min > 0 ? spec.raw_min : (spec.raw_max < 0 ? spec.raw_max : 0);
    return false;
  }
  const Steps steps = steps_of(spec, spec.has_offset ? value - spec.offset : value);
  // The float comparisons with raw_min - 0.5 and raw_max + 0.5 (never inside
  // (-0.5, 0.5), so a steps below 0.5 compares as zero does).
  std::uint32_t bits = 0;
  if (steps.infinite) {
    bits = 0x7F800000U;
  } else if (steps.mantissa != 0U) {
    bits = (static_cast<std::uint32_t>(steps.exponent + 150) << 23U) | (steps.mantissa & 0x007FFFFFU);
  }
  const std::int32_t key = std::bit_cast<std::int32_t>(steps.negative ? bits ^ 0xFFFFFFFFU : bits);
  if (key < spec.lowest_steps_key) {
    raw = spec.raw_min;
    return false;
  }
  if (key > spec.highest_steps_key) {
    raw = spec.raw_max;
    return false;
  }
  // lround: half away from zero. In range, |steps| < 2^33, so exponent < 10.
  std::int64_t magnitude = 0;
  if (steps.mantissa == 0U) {
    magnitude = 0;
  } else if (steps.exponent >= 0) {
    magnitude = static_cast<std::int64_t>(steps.mantissa) << static_cast<unsigned>(steps.exponent);
  } else if (steps.exponent > -25) {
    const auto shift = static_cast<unsigned>(-steps.exponent);
    magnitude = static_cast<std::int64_t>((steps.mantissa + (1U << (shift - 1U))) >> shift);
  }
  raw = steps.negative ? -magnitude : magnitude;
  if (raw < spec.raw_min) {
    raw = spec.raw_min;
  }
  if (raw > spec.raw_max) {
    raw = spec.raw_max;
  }
  return true;
}

constexpr float raw_to_physical(const SignalSpec& spec, std::int64_t raw) {
  return static_cast<float>(raw) * spec.factor + spec.offset;
}

// Field <-> raw for the three field kinds the generator emits.
template <typename Field>
bool field_to_raw(const SignalSpec& spec, const Field& field, std::int64_t& raw) {
  if constexpr (std::is_same_v<Field, float>) {
    return physical_to_raw(spec, field, raw);
  } else if constexpr (std::is_same_v<Field, bool>) {
    raw = field ? 1 : 0;
    return true;
  } else {
    raw = static_cast<std::int64_t>(field);
    if (raw < spec.raw_min) {
      raw = spec.raw_min;
      return false;
    }
    if (raw > spec.raw_max) {
      raw = spec.raw_max;
      return false;
    }
    return true;
  }
}

template <typename Field>
void raw_to_field(const SignalSpec& spec, std::int64_t raw, Field& field) {
  if constexpr (std::is_same_v<Field, float>) {
    field = raw_to_physical(spec, raw);
  } else if constexpr (std::is_same_v<Field, bool>) {
    field = raw != 0;
  } else {
    field = static_cast<Field>(raw);
  }
}

// Encodes message for node_id. Returns false when a value had to be saturated
// (the frame then carries the nearest valid value).
template <typename Message>
bool encode(const Message& message, std::uint8_t node_id, hal::CanFrame& frame) {
  frame = hal::CanFrame{};
  frame.id = static_cast<std::uint16_t>(Message::kBaseId + (node_id & 0x0FU));
  frame.length = Message::kLength;
  bool exact = true;
  for_each_signal(message, [&](const SignalSpec& spec, const auto& field) {
    std::int64_t raw = 0;
    exact = field_to_raw(spec, field, raw) && exact;
    put_raw(frame.data, spec, raw);
  });
  return exact;
}

// Decodes frame (its id is the caller's business). The message is filled even
// when a signal is out of range, so diagnostics can show it; callers must
// act only on DecodeStatus::ok.
template <typename Message>
DecodeStatus decode(const hal::CanFrame& frame, Message& message) {
  if (frame.length != Message::kLength) {
    return DecodeStatus::wrong_length;
  }
  bool in_range = true;
  for_each_signal(message, [&](const SignalSpec& spec, auto& field) {
    const std::int64_t raw = get_raw(frame.data, spec);
    in_range = in_range && raw >= spec.raw_min && raw <= spec.raw_max;
    raw_to_field(spec, raw, field);
  });
  return in_range ? DecodeStatus::ok : DecodeStatus::out_of_range;
}

}  // namespace kiwi::protocol
