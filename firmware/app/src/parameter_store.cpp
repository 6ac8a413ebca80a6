#include "kiwi/firmware/parameter_store.hpp"

#include <array>

#include "kiwi/firmware/crc32.hpp"

namespace kiwi::firmware {
namespace {

using Record = std::array<std::uint8_t, ParameterStore::kRecordBytes>;

void put_u32(std::uint8_t* at, std::uint32_t value) {
  for (int i = 0; i < 4; ++i) {
    at[i] = static_cast<std::uint8_t>(value >> (8 * i));
  }
}

std::uint32_t get_u32(const std::uint8_t* at) {
  std::uint32_t value = 0;
  for (int i = 0; i < 4; ++i) {
    value |= static_cast<std::uint32_t>(at[i]) << (8 * i);
  }
  return value;
}

// Sequence numbers wrap; a is newer than b when it is less than half the range ahead.
bool newer(std::uint32_t a, std::uint32_t b) {
  return static_cast<std::int32_t>(a - b) > 0;
}

}  // namespace

bool ParameterStore::read_record(std::size_t page, Parameters::Values& values,
                                 std::uint32_t& sequence) const {
  if (page >= hal::FlashPages::kPageCount || flash_.page_size() < kRecordBytes) {
    return false;
  }
  Record record{};
  if (!flash_.read(page, 0, record.data(), record.size())) {
    return false;
  }
  if (get_u32(&record[0]) != kMagic || get_u32(&record[8]) != protocol::kParameterTableSignature ||
      (record[12] | (record[13] << 8)) != static_cast<int>(kParameterCount) || record[14] != 0 ||
      record[15] != 0) {
    return false;
  }
  if (get_u32(&record[kCommitOffset]) != kCommit ||
      get_u32(&record[kCrcOffset]) != crc32(record.data(), kCrcOffset)) {
    return false;
  }
  Parameters::Values candidate{};
  for (std::size_t i = 0; i < kParameterCount; ++i) {
    candidate[i] = static_cast<std::int32_t>(get_u32(&record[kHeaderBytes + 4 * i]));
  }
  Parameters check;
  if (!check.assign(candidate)) {
    return false;  // written by firmware with other limits: not ours to trust
  }
  values = candidate;
  sequence = get_u32(&record[4]);
  return true;
}

StoreLoadResult ParameterStore::load(Parameters& parameters) {
  StoreLoadResult result;
  have_current_ = false;
  for (std::size_t page = 0; page < hal::FlashPages::kPageCount; ++page) {
    Parameters::Values values{};
    std::uint32_t sequence = 0;
    if (!read_record(page, values, sequence)) {
      continue;
    }
    if (!have_current_ || newer(sequence, current_sequence_)) {
      have_current_ = true;
      current_page_ = page;
      current_sequence_ = sequence;
      parameters.assign(values);
      result = StoreLoadResult{true, page, sequence};
    }
  }
  return result;
}

bool ParameterStore::save(const Parameters& parameters) {
  if (flash_.page_size() < kRecordBytes) {
    return false;
  }
  const std::size_t page = have_current_ ? (current_page_ + 1) % hal::FlashPages::kPageCount : 0;
  const std::uint32_t sequence = have_current_ ? current_sequence_ + 1U : 1U;
  Record record{};
  put_u32(&record[0], kMagic);
  put_u32(&record[4], sequence);
  put_u32(&record[8], protocol::kParameterTableSignature);
  record[12] = static_cast<std::uint8_t>(kParameterCount & 0xFFU);
  record[13] = static_cast<std::uint8_t>(kParameterCount >> 8U);
  for (std::size_t i = 0; i < kParameterCount; ++i) {
    put_u32(&record[kHeaderBytes + 4 * i], static_cast<std::uint32_t>(parameters.values()[i]));
  }
  put_u32(&record[kCrcOffset], crc32(record.data(), kCrcOffset));
  put_u32(&record[kCommitOffset], kCommit);
  if (!flash_.erase(page) || !flash_.write(page, 0, record.data(), kCommitOffset) ||
      !flash_.write(page, kCommitOffset, &record[kCommitOffset], 4)) {
    return false;
  }
  // Trust only what reads back.
  Parameters::Values readback{};
  std::uint32_t readback_sequence = 0;
  if (!read_record(page, readback, readback_sequence) || readback != parameters.values()) {
    return false;
  }
  have_current_ = true;
  current_page_ = page;
  current_sequence_ = sequence;
  return true;
}

}  // namespace kiwi::firmware
