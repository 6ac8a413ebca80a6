// What the tick does to floats besides arithmetic (comparisons with a limit,
// finiteness, a ±1 factor), in integer operations on the float's bits where
// the core has no FPU and each float operation is a library call (Cortex-M3:
// −800 instructions a tick for the safety checks' comparisons alone). With an
// FPU the float instruction is shorter (STM32F405: +13 on bits), and it stays.
// Every result is exactly the float operation's, for every input (NaN, ±0,
// subnormals, infinities): IEEE 754 orders the non-negative floats as their
// bit patterns read as unsigned integers, and every NaN pattern lies above
// +inf's. The limits are ≥ 0 (the parameters' ranges; −0 counts as +0), never NaN.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>

namespace kiwi::firmware {

#if defined(__arm__) && !defined(__ARM_FP)
inline constexpr bool kSoftFloat = true;
#else
inline constexpr bool kSoftFloat = false;
#endif

inline constexpr std::uint32_t kSignBit = 0x80000000U;
inline constexpr std::uint32_t kInfinityBits = 0x7F800000U;

[[nodiscard]] constexpr std::uint32_t magnitude_bits(float x) {
  return std::bit_cast<std::uint32_t>(x) & ~kSignBit;
}

namespace on_bits {

// The sign bit when x is not finite: its exponent field is all ones, so
// adding the field's lowest bit carries out of it. ORed over many values.
[[nodiscard]] constexpr std::uint32_t not_finite_bit(float x) {
  return ((std::bit_cast<std::uint32_t>(x) & kInfinityBits) + 0x00800000U) & kSignBit;
}

// a == b: the same bits, unless NaN (equal to nothing), or both zeros (+0 == −0).
[[nodiscard]] constexpr bool equal(float a, float b) {
  const std::uint32_t x = std::bit_cast<std::uint32_t>(a);
  const std::uint32_t y = std::bit_cast<std::uint32_t>(b);
  return (x == y && (x & ~kSignBit) <= kInfinityBits) || ((x | y) & ~kSignBit) == 0;
}

// |x| > limit: false for NaN, whose magnitude lies above +inf's.
[[nodiscard]] constexpr bool magnitude_above(float x, float limit) {
  const std::uint32_t m = magnitude_bits(x);
  return m > magnitude_bits(limit) && m <= kInfinityBits;
}

// |x| < limit: false for NaN (above every limit's bits).
[[nodiscard]] constexpr bool magnitude_below(float x, float limit) {
  return magnitude_bits(x) < magnitude_bits(limit);
}

// x > limit: a negative x (sign bit set, even −0) reads above +inf and is out.
[[nodiscard]] constexpr bool above(float x, float limit) {
  const std::uint32_t b = std::bit_cast<std::uint32_t>(x);
  return b > magnitude_bits(limit) && b <= kInfinityBits;
}

// x < limit: every negative number down to −inf, or a non-negative one
// below the limit's bits (−0 taken as +0, which it equals).
[[nodiscard]] constexpr bool below(float x, float limit) {
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(x);
  const std::uint32_t b = bits == kSignBit ? 0U : bits;
  return b < magnitude_bits(limit) || b - (kSignBit + 1U) < kInfinityBits;
}

}  // namespace on_bits

[[nodiscard]] inline bool is_finite(float x) {
  return kSoftFloat ? on_bits::not_finite_bit(x) == 0 : std::isfinite(x);
}
[[nodiscard]] inline bool equal(float a, float b) {
  return kSoftFloat ? on_bits::equal(a, b) : a == b;
}
// Every entry of two 3-vectors equal (Eigen's ==).
template <typename A, typename B>
[[nodiscard]] bool equal3(const A& a, const B& b) {
  return equal(a(0), b(0)) && equal(a(1), b(1)) && equal(a(2), b(2));
}
[[nodiscard]] inline bool magnitude_above(float x, float limit) {
  return kSoftFloat ? on_bits::magnitude_above(x, limit) : std::fabs(x) > limit;
}
[[nodiscard]] inline bool magnitude_below(float x, float limit) {
  return kSoftFloat ? on_bits::magnitude_below(x, limit) : std::fabs(x) < limit;
}
[[nodiscard]] inline bool above(float x, float limit) {
  return kSoftFloat ? on_bits::above(x, limit) : x > limit;
}
[[nodiscard]] inline bool below(float x, float limit) {
  return kSoftFloat ? on_bits::below(x, limit) : x < limit;
}

// A ±1 factor (a motor's polarity): a multiply with an FPU, a flip of the
// sign bit without one.
struct Sign {
  float factor = 1.0F;
  std::uint32_t bit = 0;

  [[nodiscard]] static constexpr Sign negative_if(bool negative) {
    return negative ? Sign{-1.0F, kSignBit} : Sign{};
  }
  [[nodiscard]] float apply(float x) const {
    return kSoftFloat ? std::bit_cast<float>(std::bit_cast<std::uint32_t>(x) ^ bit) : x * factor;
  }
};

}  // namespace kiwi::firmware
