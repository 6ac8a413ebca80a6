// The signature of a stored record's layout: FNV-1a (32 bit) over its entries
// in order, each "name/" or, for an entry of several values, "name:size/".
// A record stored by firmware whose list differs (renamed, reordered,
// resized) carries another signature and is not decoded into the wrong
// fields. The parameter record (parameter_table.hpp) and the uploaded gain
// set (firmware gain_payload.hpp) use it; kiwidrive's gains.py hashes alike.
#pragma once

#include <cstddef>
#include <cstdint>

namespace kiwi::protocol {

class LayoutSignature {
 public:
  constexpr void add(const char* name) {
    text(name);
    byte('/');
  }
  constexpr void add(const char* name, std::size_t size) {
    text(name);
    byte(':');
    decimal(size);
    byte('/');
  }
  [[nodiscard]] constexpr std::uint32_t value() const { return hash_; }

 private:
  constexpr void byte(char c) { hash_ = (hash_ ^ static_cast<std::uint8_t>(c)) * 16777619U; }
  constexpr void text(const char* s) {
    for (; *s != '\0'; ++s) {
      byte(*s);
    }
  }
  constexpr void decimal(std::size_t n) {
    if (n >= 10) {
      decimal(n / 10);
    }
    byte(static_cast<char>('0' + n % 10));
  }

  std::uint32_t hash_ = 2166136261U;
};

}  // namespace kiwi::protocol
