// Q-format arithmetic for FPU-less targets (Cortex-M3): values are int32 with
// a per-signal number of fraction bits chosen at gain-generation time; products
// accumulate in int64 (one SMLAL each on the M3) and are shifted back with
// rounding and saturation.
//
// A FixedMatrix stores each entry pre-scaled for its input column's format, so
// that every product of a row lands in one accumulator format; one shift per
// row then gives the output format:
//   entry(r, c) = round(M(r, c) · 2^(acc_bits(r) − in_bits(c))),   out(r) = Σ entry·x >> shift(r)
// with |entry| ≤ 2^27 and |x| ≤ 2^31, a row of up to 12 products stays below 2^62.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace kiwi::control::fixed {

inline constexpr int kEntryBits = 27;

// v fits in int32 when its low word, sign-extended, is v again: on a 32-bit
// core one compare of the high word with the low word's sign, not two 64-bit ones.
constexpr std::int32_t saturate_to_int32(std::int64_t v) {
  const auto low = static_cast<std::int32_t>(static_cast<std::uint32_t>(v));
  if (std::int64_t{low} != v) {
    return v < 0 ? INT32_MIN : INT32_MAX;
  }
  return low;
}

// Arithmetic right shift with round-half-up; shift in [0, 62].
// ⌊(v + 2^(s−1)) / 2^s⌋ = ⌊(⌊v / 2^(s−1)⌋ + 1) / 2⌋: no 64-bit constant to build.
constexpr std::int64_t round_shift(std::int64_t v, int shift) {
  if (shift <= 0) {
    return v;
  }
  return ((v >> (shift - 1)) + 1) >> 1;
}

// saturate_to_int32(round_shift(v, shift)), exactly, on the value's 32-bit
// words: a 32-bit core has no 64-bit shifter, and a 64-bit shift by a
// run-time amount is a branchless sequence for either word order; here each
// word is shifted once and the rounding bit is added to the low word.
constexpr std::int32_t round_shift_to_int32(std::int64_t v, int shift) {
  if (shift <= 0) {
    return saturate_to_int32(v);
  }
  const auto bits = static_cast<std::uint64_t>(v);
  const auto hi = static_cast<std::int32_t>(static_cast<std::uint32_t>(bits >> 32U));
  const auto lo = static_cast<std::uint32_t>(bits);
  if (shift < 32) {
    const auto s = static_cast<unsigned>(shift);
    const std::uint32_t round_bit = (lo >> (s - 1U)) & 1U;  // bit s−1: the half
    std::uint32_t result_lo = ((lo >> s) | (static_cast<std::uint32_t>(hi) << (32U - s))) + round_bit;
    // hi >> s lies within ±2^30, so the carry cannot overflow it.
    const std::int32_t result_hi = (hi >> s) + static_cast<std::int32_t>(result_lo < round_bit);
    if (result_hi != (static_cast<std::int32_t>(result_lo) >> 31)) {
      return result_hi < 0 ? INT32_MIN : INT32_MAX;
    }
    return static_cast<std::int32_t>(result_lo);
  }
  // From 32 on the result is the high word shifted, within int32 but for
  // 2^31 itself (hi = INT32_MAX rounded up at shift 32).
  const auto s = static_cast<unsigned>(shift - 32);
  const std::uint32_t round_bit = s == 0U ? lo >> 31U : static_cast<std::uint32_t>(hi >> (s - 1U)) & 1U;
  const std::int32_t high = hi >> s;
  if (high == INT32_MAX && round_bit != 0U) {
    return INT32_MAX;
  }
  return high + static_cast<std::int32_t>(round_bit);
}

// The 32-bit sum, or the end of the range it left: on the M3 an add and a
// branch on the overflow flag, not a 64-bit add and a compare.
constexpr std::int32_t add_sat(std::int32_t a, std::int32_t b) {
  std::int32_t sum = 0;
  if (__builtin_add_overflow(a, b, &sum)) {
    return b < 0 ? INT32_MIN : INT32_MAX;
  }
  return sum;
}
constexpr std::int32_t sub_sat(std::int32_t a, std::int32_t b) {
  std::int32_t difference = 0;
  if (__builtin_sub_overflow(a, b, &difference)) {
    return b > 0 ? INT32_MIN : INT32_MAX;
  }
  return difference;
}

// acc + a·b in 64 bits, on the M3 one SMLAL by hand: GCC computes a product
// that several rows share (a repeated entry times the same input) once, as
// SMULL, and adds it to each row in two instructions, where SMLAL is one.
constexpr std::int64_t multiply_add(std::int64_t acc, std::int32_t a, std::int32_t b) {
#if defined(__ARM_ARCH_7M__)
  if (!std::is_constant_evaluated()) {
    asm("smlal %Q0, %R0, %1, %2" : "+r"(acc) : "r"(a), "r"(b));
    return acc;
  }
#endif
  return acc + std::int64_t{a} * b;
}

// ⌊n / d⌋ for d > 0, when it fits 32 bits (n's high word below d), else
// false. Two 32-bit hardware divisions of 16-bit digits on the normalised
// divisor (Hacker's Delight, divlu), not the ~120-instruction 64-bit
// library division of the M3.
constexpr bool divide_to_uint32(std::uint64_t n, std::uint32_t d, std::uint32_t& quotient) {
  const auto high = static_cast<std::uint32_t>(n >> 32U);
  const auto low = static_cast<std::uint32_t>(n);
  if (d == 0U || high >= d) {
    return false;
  }
  if (high == 0U) {
    quotient = low / d;
    return true;
  }
  constexpr std::uint32_t kDigit = 1U << 16U;
  const auto s = static_cast<unsigned>(std::countl_zero(d));
  const std::uint32_t v = d << s;
  const std::uint32_t v1 = v >> 16U;
  const std::uint32_t v0 = v & 0xFFFFU;
  const std::uint32_t n32 = s == 0U ? high : (high << s) | (low >> (32U - s));
  const std::uint32_t n10 = low << s;
  const std::uint32_t n1 = n10 >> 16U;
  const std::uint32_t n0 = n10 & 0xFFFFU;
  // Each digit estimated from the top digits, then corrected (at most twice).
  const auto digit = [v1, v0](std::uint32_t top, std::uint32_t next) {
    std::uint32_t q = top / v1;
    std::uint32_t r = top - q * v1;
    while (q >= kDigit || q * v0 > ((r << 16U) | next)) {
      --q;
      r += v1;
      if (r >= kDigit) {
        break;
      }
    }
    return q;
  };
  const std::uint32_t q1 = digit(n32, n1);
  const std::uint32_t n21 = (n32 << 16U) + n1 - q1 * v;
  const std::uint32_t q0 = digit(n21, n0);
  quotient = (q1 << 16U) + q0;
  return true;
}

// A scalar gain in the same scheme: y = x·value >> shift.
struct FixedScalar {
  std::int32_t value = 0;
  std::int8_t shift = 0;
  [[nodiscard]] constexpr std::int32_t apply(std::int32_t x) const {
    return round_shift_to_int32(std::int64_t{x} * value, shift);
  }
  // apply() for a running sum: the rounding remainder is carried into the next
  // call, so Σ outputs stays within one LSB of Σ x·value·2^−shift (a plain
  // rounding of a steady x adds the same error every tick).
  constexpr std::int32_t apply_carrying(std::int32_t x, std::int64_t& carry) const {
    const std::int64_t exact = std::int64_t{x} * value + carry;
    const std::int32_t y = round_shift_to_int32(exact, shift);
    carry = shift > 0 ? exact - (std::int64_t{y} << shift) : 0;
    return y;
  }
};

template <int R, int C>
struct FixedMatrix {
  static constexpr auto kRows = static_cast<std::size_t>(R);
  static constexpr auto kCols = static_cast<std::size_t>(C);
  std::array<std::array<std::int32_t, C>, R> entry{};
  std::array<std::int8_t, R> shift{};

  // y = M·x in 64 bits, not saturated to the output format.
  constexpr void apply_wide(const std::int32_t* x, std::int64_t* y) const {
    for (int r = 0; r < R; ++r) {
      y[r] = round_shift(row_sum(r, x, true), shift[static_cast<std::size_t>(r)]);
    }
  }

  // y = M·x, every row with its own shift. apply() leaves the products to
  // the compiler, which drops the zero entries of a built-in set (diagonal
  // blocks); apply_dense() makes every one a multiply_add, shorter for full
  // rows (M3 observer 794 against 680 instructions a tick, measured).
  constexpr void apply(const std::int32_t* x, std::int32_t* y) const { rows(x, y, false); }
  constexpr void apply_dense(const std::int32_t* x, std::int32_t* y) const { rows(x, y, true); }

  // Whether every 3×3 block is a·I + b·(11ᵀ − I) entry for entry and the three
  // rows of each block row share one shift: the wheel-symmetric form
  // (WheelSymmetricBlock, drive_controller.hpp), which identical motors give.
  [[nodiscard]] constexpr bool wheel_symmetric() const {
    if constexpr (R % 3 != 0 || C % 3 != 0) {
      return false;
    }
    for (std::size_t r = 0; r < kRows; ++r) {
      const std::size_t top = r - r % 3;
      if (shift[r] != shift[top]) {
        return false;
      }
      for (std::size_t c = 0; c < kCols; ++c) {
        const std::size_t left = c - c % 3;
        const bool diagonal = r % 3 == c % 3;
        if (entry[r][c] != entry[top][diagonal ? left : left + 1]) {
          return false;
        }
      }
    }
    return true;
  }

  // apply_dense() and apply_wide() of a wheel_symmetric() matrix (of any
  // other, a wrong result: the caller checks the form once). Row w of
  // block row I is Σ_J b_IJ·ΣX_J + Σ_J (a_IJ − b_IJ)·X_J,w, the dense row sum
  // exactly (the same integers, summed in another order within int64): the
  // b·ΣX part is the three rows' common one, so each 3×3 block costs six
  // products, not nine.
  constexpr void apply_symmetric(const std::int32_t* x, std::int32_t* y) const {
    symmetric_rows(x, [y](std::size_t r, std::int64_t v) { y[r] = saturate_to_int32(v); });
  }
  constexpr void apply_symmetric_wide(const std::int32_t* x, std::int64_t* y) const {
    symmetric_rows(x, [y](std::size_t r, std::int64_t v) { y[r] = v; });
  }

 private:
  template <typename Store>
  [[gnu::always_inline]] constexpr void symmetric_rows(const std::int32_t* x, Store store) const {
    for (std::size_t i = 0; i < kRows; i += 3) {
      std::int64_t common = 0;
      for (std::size_t j = 0; j < kCols; j += 3) {
        for (std::size_t k = 0; k < 3; ++k) {
          common = multiply_add(common, entry[i][j + 1], x[j + k]);
        }
      }
      for (std::size_t k = 0; k < 3; ++k) {
        std::int64_t acc = common;
        for (std::size_t j = 0; j < kCols; j += 3) {
          acc = multiply_add(acc, entry[i][j] - entry[i][j + 1], x[j + k]);
        }
        store(i + k, round_shift(acc, shift[i]));
      }
    }
  }

  // Always inlined, so `dense` is a constant in each caller. The 64-bit shift
  // here, not round_shift_to_int32: inlined into the rows it is shorter on
  // the M3 (observer 890 against 961 instructions, measured).
  [[gnu::always_inline]] constexpr void rows(const std::int32_t* x, std::int32_t* y, bool dense) const {
    for (int r = 0; r < R; ++r) {
      y[r] = saturate_to_int32(round_shift(row_sum(r, x, dense), shift[static_cast<std::size_t>(r)]));
    }
  }

  // Row r of M·x in 64 bits, before its shift.
  [[gnu::always_inline]] constexpr std::int64_t row_sum(int r, const std::int32_t* x, bool dense) const {
    std::int64_t acc = 0;
    for (int c = 0; c < C; ++c) {
      const std::int32_t e = entry[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
      if (dense) {
        acc = multiply_add(acc, e, x[c]);
      } else {
        acc += std::int64_t{e} * x[c];
      }
    }
    return acc;
  }
};

}  // namespace kiwi::control::fixed
