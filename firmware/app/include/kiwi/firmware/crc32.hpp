// CRC-32 (IEEE 802.3, reflected, as zlib's crc32), bitwise: a parameter
// record is about 150 bytes and written rarely, so no 1 KiB table in flash.
// Chains: crc32_update(crc32(a), b) is the CRC of a followed by b.
#pragma once

#include <cstddef>
#include <cstdint>

namespace kiwi::firmware {

constexpr std::uint32_t crc32_update(std::uint32_t crc, const std::uint8_t* bytes, std::size_t count) {
  crc = ~crc;
  for (std::size_t i = 0; i < count; ++i) {
    crc ^= bytes[i];
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc >> 1U) ^ (0xEDB88320U & (0U - (crc & 1U)));
    }
  }
  return ~crc;
}

constexpr std::uint32_t crc32(const std::uint8_t* bytes, std::size_t count) {
  return crc32_update(0, bytes, count);
}

// The same CRC four bits at a time through a 64-byte table: the capture's CRC
// runs in the CAN poll of a 20 kHz tick, where the bitwise loop costs too much.
constexpr std::uint32_t crc32_update_by_nibble(std::uint32_t crc, const std::uint8_t* bytes,
                                               std::size_t count) {
  constexpr std::uint32_t kTable[16] = {
      0x00000000U, 0x1DB71064U, 0x3B6E20C8U, 0x26D930ACU, 0x76DC4190U, 0x6B6B51F4U, 0x4DB26158U, 0x5005713CU,
      0xEDB88320U, 0xF00F9344U, 0xD6D6A3E8U, 0xCB61B38CU, 0x9B64C2B0U, 0x86D3D2D4U, 0xA00AE278U, 0xBDBDF21CU};
  crc = ~crc;
  for (std::size_t i = 0; i < count; ++i) {
    crc ^= bytes[i];
    crc = (crc >> 4U) ^ kTable[crc & 0x0FU];
    crc = (crc >> 4U) ^ kTable[crc & 0x0FU];
  }
  return ~crc;
}

}  // namespace kiwi::firmware
