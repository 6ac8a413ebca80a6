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
  return write_page(parameters.values(), GainSource{});
}

bool ParameterStore::save_gains(const std::uint8_t* payload, std::size_t bytes, std::uint32_t crc) {
  if (!holds_gains(bytes)) {
    return false;
  }
  Parameters saved;  // the defaults unless a record is saved
  Parameters::Values values = saved.values();
  std::uint32_t sequence = 0;
  if (have_current_ && !read_record(current_page_, values, sequence)) {
    return false;
  }
  return write_page(values, GainSource{payload, bytes, crc});
}

bool ParameterStore::read_gain_header(std::size_t page, std::size_t& bytes, std::uint32_t& crc) const {
  std::array<std::uint8_t, kGainHeaderBytes> header{};
  if (!holds_gains(0) || !flash_.read(page, kGainRecordOffset, header.data(), header.size()) ||
      get_u32(&header[0]) != kGainMagic || get_u32(&header[12]) != 0 || !holds_gains(get_u32(&header[4]))) {
    return false;
  }
  bytes = get_u32(&header[4]);
  crc = get_u32(&header[8]);
  return true;
}

bool ParameterStore::load_gains(std::uint8_t* payload, std::size_t capacity, std::size_t& bytes,
                                std::uint32_t& crc) const {
  std::size_t stored_bytes = 0;
  std::uint32_t stored_crc = 0;
  if (!have_current_ || !read_gain_header(current_page_, stored_bytes, stored_crc) ||
      stored_bytes > capacity ||
      !flash_.read(current_page_, kGainRecordOffset + kGainHeaderBytes, payload, stored_bytes) ||
      crc32_update_by_nibble(0, payload, stored_bytes) != stored_crc) {
    return false;
  }
  bytes = stored_bytes;
  crc = stored_crc;
  return true;
}

// Copies the gain record in chunks: no page-sized buffer on the stack.
bool ParameterStore::copy_gains(std::size_t from_page, std::size_t to_page) {
  std::size_t bytes = 0;
  std::uint32_t crc = 0;
  if (!read_gain_header(from_page, bytes, crc)) {
    return true;  // nothing to keep
  }
  std::array<std::uint8_t, 64> chunk{};
  const std::size_t end = kGainRecordOffset + kGainHeaderBytes + bytes;
  for (std::size_t at = kGainRecordOffset; at < end; at += chunk.size()) {
    const std::size_t count = end - at < chunk.size() ? end - at : chunk.size();
    if (!flash_.read(from_page, at, chunk.data(), count) || !flash_.write(to_page, at, chunk.data(), count)) {
      return false;
    }
  }
  return true;
}

// Whether page's gain record reads back whole: a header, and a payload that
// matches its CRC (read in chunks: no page-sized buffer on the stack).
bool ParameterStore::gains_read_back(std::size_t page) const {
  std::size_t bytes = 0;
  std::uint32_t crc = 0;
  if (!read_gain_header(page, bytes, crc)) {
    return false;
  }
  std::array<std::uint8_t, 64> chunk{};
  std::uint32_t running = 0;
  for (std::size_t at = 0; at < bytes; at += chunk.size()) {
    const std::size_t count = bytes - at < chunk.size() ? bytes - at : chunk.size();
    if (!flash_.read(page, kGainRecordOffset + kGainHeaderBytes + at, chunk.data(), count)) {
      return false;
    }
    running = crc32_update_by_nibble(running, chunk.data(), count);
  }
  return running == crc;
}

bool ParameterStore::write_page(const Parameters::Values& values, const GainSource& gains) {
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
    put_u32(&record[kHeaderBytes + 4 * i], static_cast<std::uint32_t>(values[i]));
  }
  put_u32(&record[kCrcOffset], crc32(record.data(), kCrcOffset));
  put_u32(&record[kCommitOffset], kCommit);
  if (!flash_.erase(page)) {
    return false;
  }
  // The gain record first: the parameter record's commit word, last, commits both.
  std::size_t kept_bytes = 0;
  std::uint32_t kept_crc = 0;
  const bool page_gets_gains =
      gains.payload != nullptr || (have_current_ && read_gain_header(current_page_, kept_bytes, kept_crc));
  if (gains.payload != nullptr) {
    std::array<std::uint8_t, kGainHeaderBytes> header{};
    put_u32(&header[0], kGainMagic);
    put_u32(&header[4], static_cast<std::uint32_t>(gains.bytes));
    put_u32(&header[8], gains.crc);
    if (!flash_.write(page, kGainRecordOffset, header.data(), header.size()) ||
        !flash_.write(page, kGainRecordOffset + kGainHeaderBytes, gains.payload, gains.bytes)) {
      return false;
    }
  } else if (have_current_ && !copy_gains(current_page_, page)) {
    return false;
  }
  if (page_gets_gains && !gains_read_back(page)) {
    return false;  // not committed: the old page, with its set, stays the newest
  }
  if (!flash_.write(page, 0, record.data(), kCommitOffset) ||
      !flash_.write(page, kCommitOffset, &record[kCommitOffset], 4)) {
    return false;
  }
  // Trust only what reads back.
  Parameters::Values readback{};
  std::uint32_t readback_sequence = 0;
  if (!read_record(page, readback, readback_sequence) || readback != values) {
    return false;
  }
  have_current_ = true;
  current_page_ = page;
  current_sequence_ = sequence;
  return true;
}

}  // namespace kiwi::firmware
