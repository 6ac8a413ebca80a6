// Parameters in two flash pages so that a save interrupted at any byte (power
// loss) never leaves the drive without a valid configuration.
//
// Record (little-endian), at the start of a page:
//   0  magic "KWP1"       4  sequence         8  table signature
//   12 count (u16)        14 zero (u16)       16 count x i32 values (milli)
//   16+4n CRC-32 of bytes 0 .. 16+4n-1        20+4n commit word 0x5AA5C33C
// A save erases the page that does NOT hold the newest valid record, writes
// the record and its CRC, and writes the commit word last. A record counts
// only with the exact commit word, a matching CRC, the current table layout
// and values that pass the range checks, so a page cut off anywhere before the
// last byte of the commit word is ignored and the other page still holds the
// previous record. Of two valid records the one with the later sequence wins.
//
// A page may also hold an uploaded gain set, a record of its own at
// kGainRecordOffset, written before the parameter record and so committed by
// its commit word: the gain set of a page counts only when its parameter
// record does. Every save writes both, the one not being saved copied from the
// current page, so saving parameters keeps the gain set and storing a gain set
// keeps the saved parameter values.
//   0 magic "KWG1"   4 payload bytes   8 CRC-32 of the payload   12 zero
//   16 payload (gain_payload.hpp)
#pragma once

#include <cstddef>
#include <cstdint>

#include "kiwi/firmware/parameters.hpp"
#include "kiwi/hal/storage.hpp"

namespace kiwi::firmware {

struct StoreLoadResult {
  bool loaded = false;  // false: no valid record, defaults in use
  std::size_t page = 0;
  std::uint32_t sequence = 0;
};

class ParameterStore {
 public:
  static constexpr std::uint32_t kMagic = 0x3150574BU;  // "KWP1"
  static constexpr std::uint32_t kCommit = 0x5AA5C33CU;
  static constexpr std::size_t kHeaderBytes = 16;
  // The CRC and the commit word share the record's last 8-byte word, so on
  // flash that programs 64-bit words (STM32G4) the commit lands with the CRC.
  static constexpr std::size_t kCrcOffset = (kHeaderBytes + 4 * kParameterCount + 7) / 8 * 8;
  static constexpr std::size_t kCommitOffset = kCrcOffset + 4;
  static constexpr std::size_t kRecordBytes = kCommitOffset + 4;
  static constexpr std::uint32_t kGainMagic = 0x31475744U;  // "KWG1"
  static constexpr std::size_t kGainRecordOffset = 256;
  static constexpr std::size_t kGainHeaderBytes = 16;
  static_assert(kRecordBytes <= kGainRecordOffset, "the parameter record runs into the gain record");

  explicit ParameterStore(hal::FlashPages& flash) : flash_(flash) {}

  // Loads the newest valid record into parameters (left unchanged when none).
  StoreLoadResult load(Parameters& parameters);
  // Saves into the other page; false when the flash refused (the previous
  // record then stays the newest valid one).
  bool save(const Parameters& parameters);

  // Decodes and validates the record in page (for tests and diagnostics).
  bool read_record(std::size_t page, Parameters::Values& values, std::uint32_t& sequence) const;

  // Whether the pages have room for a gain set of `bytes`.
  [[nodiscard]] bool holds_gains(std::size_t bytes) const {
    return flash_.page_size() >= kGainRecordOffset + kGainHeaderBytes + bytes;
  }
  // Saves a gain set with the saved parameter values (the defaults when none
  // are saved) into the other page; false when the flash refused or has no room.
  bool save_gains(const std::uint8_t* payload, std::size_t bytes, std::uint32_t crc);
  // The gain set of the newest valid page into payload (at most capacity
  // bytes); false when it holds none (or one that fails its CRC).
  bool load_gains(std::uint8_t* payload, std::size_t capacity, std::size_t& bytes, std::uint32_t& crc) const;

 private:
  struct GainSource {
    const std::uint8_t* payload = nullptr;  // new bytes, or nullptr: copy the current page's
    std::size_t bytes = 0;
    std::uint32_t crc = 0;
  };
  bool write_page(const Parameters::Values& values, const GainSource& gains);
  bool copy_gains(std::size_t from_page, std::size_t to_page);
  [[nodiscard]] bool read_gain_header(std::size_t page, std::size_t& bytes, std::uint32_t& crc) const;
  [[nodiscard]] bool gains_read_back(std::size_t page) const;

  hal::FlashPages& flash_;
  bool have_current_ = false;
  std::size_t current_page_ = 0;
  std::uint32_t current_sequence_ = 0;
};

}  // namespace kiwi::firmware
