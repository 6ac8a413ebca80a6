// Float comparisons with a limit in integer arithmetic on the float's bits,
// with exactly the float comparison's result for every input (NaN, ±0,
// subnormals, infinities): IEEE 754 orders the non-negative floats as their
// bit patterns read as unsigned integers, and every NaN pattern lies above
// +inf's. The safety checks make some thirty such comparisons a tick; on a
// core without an FPU each float comparison is a library call, and these
// take their place (Cortex-M3 tick −800 instructions). With an FPU the
// float comparison is shorter (STM32F405 +13), and it stays.
// The limits are ≥ 0 (the parameters' ranges; −0 counts as +0), never NaN.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>

namespace kiwi::firmware {

#if defined(__arm__) && !defined(__ARM_FP)
inline constexpr bool kFloatCompareOnBits = true;
#else
inline constexpr bool kFloatCompareOnBits = false;
#endif

inline constexpr std::uint32_t kSignBit = 0x80000000U;
inline constexpr std::uint32_t kInfinityBits = 0x7F800000U;

[[nodiscard]] constexpr std::uint32_t magnitude_bits(float x) {
  return std::bit_cast<std::uint32_t>(x) & ~kSignBit;
}

namespace on_bits {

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

[[nodiscard]] inline bool magnitude_above(float x, float limit) {
  return kFloatCompareOnBits ? on_bits::magnitude_above(x, limit) : std::fabs(x) > limit;
}
[[nodiscard]] inline bool magnitude_below(float x, float limit) {
  return kFloatCompareOnBits ? on_bits::magnitude_below(x, limit) : std::fabs(x) < limit;
}
[[nodiscard]] inline bool above(float x, float limit) {
  return kFloatCompareOnBits ? on_bits::above(x, limit) : x > limit;
}
[[nodiscard]] inline bool below(float x, float limit) {
  return kFloatCompareOnBits ? on_bits::below(x, limit) : x < limit;
}

}  // namespace kiwi::firmware
