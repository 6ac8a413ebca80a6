// Helpers shared by the fuzz targets: a byte reader over the fuzzer's input
// and a check that aborts (libFuzzer reports it as a crash, CTest as a failure).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <type_traits>

#define FUZZ_CHECK(condition)                                                                      \
  do {                                                                                             \
    if (!(condition)) {                                                                            \
      std::fprintf(stderr, "%s:%d: fuzz property violated: %s\n", __FILE__, __LINE__, #condition); \
      std::abort();                                                                                \
    }                                                                                              \
  } while (false)

namespace kiwi::fuzz {

// Reads little-endian values from the front of the input; past the end every
// read yields zero bytes, so targets never need to bounds-check.
class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  [[nodiscard]] bool empty() const { return position_ >= size_; }
  [[nodiscard]] std::size_t remaining() const { return empty() ? 0 : size_ - position_; }

  std::uint8_t byte() { return position_ < size_ ? data_[position_++] : std::uint8_t{0}; }

  template <typename T>
  T value() {
    static_assert(std::is_trivially_copyable_v<T>);
    // Byte by byte into an integer, then copied: a byte array filled in a loop
    // trips GCC 12's -O3 -Wstringop-overflow false positive here.
    static_assert(sizeof(T) <= sizeof(std::uint64_t));
    std::uint64_t raw = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      raw |= static_cast<std::uint64_t>(byte()) << (8U * i);
    }
    T result;
    std::memcpy(&result, &raw, sizeof(T));  // little-endian host: the first bytes of raw
    return result;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t position_ = 0;
};

}  // namespace kiwi::fuzz
