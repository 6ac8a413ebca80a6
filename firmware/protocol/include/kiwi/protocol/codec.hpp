// Bit-level codec for the kiwidrive CAN frames. The per-message signal tables
// are generated from protocol.json (kiwi/protocol/frames.hpp); this file holds
// the generic packing that the generated tables drive, so the DBC written from
// the same tables and the firmware cannot disagree about a layout.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <type_traits>

#include "kiwi/hal/can.hpp"

namespace kiwi::protocol {

// One signal: little-endian (Intel) bit field, physical = raw * factor + offset.
struct SignalSpec {
  const char* name;
  std::uint8_t start_bit;
  std::uint8_t bit_length;
  bool is_signed;
  float factor;
  float offset;
  std::int64_t raw_min;  // decode rejects raw values outside [raw_min, raw_max]
  std::int64_t raw_max;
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

// Physical value to raw: rounded to the nearest step, saturated at the valid
// range. Returns false when the value had to be saturated or was not finite
// (non-finite values encode as the raw value closest to zero).
inline bool physical_to_raw(const SignalSpec& spec, float value, std::int64_t& raw) {
  if (!std::isfinite(value)) {
    raw = spec.raw_min > 0 ? spec.raw_min : (spec.raw_max < 0 ? spec.raw_max : 0);
    return false;
  }
  const float steps = (value - spec.offset) / spec.factor;
  const auto lowest = static_cast<float>(spec.raw_min);
  const auto highest = static_cast<float>(spec.raw_max);
  if (steps < lowest - 0.5F) {
    raw = spec.raw_min;
    return false;
  }
  if (steps > highest + 0.5F) {
    raw = spec.raw_max;
    return false;
  }
  raw = std::lround(steps);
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
