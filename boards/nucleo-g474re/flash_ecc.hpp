// A read of a flash double word whose ECC cannot correct it (two or more bits
// wrong: ECCD) completes with the stored bits and raises the NMI (RM0440
// 3.3.7). A power cut while a double word is programmed leaves it that way.
// In the parameter pages that is a record that never finished: the read
// fails and the parameter store uses the other page. A halt here would stop
// the drive at every start, since every start reads the record again.
// Anywhere else (the image, system memory) the drive cannot go on.
// Pure logic: the NMI handler passes FLASH_ECCR; host_tests/boards checks it.
#pragma once

#include <cstddef>
#include <cstdint>

#include "board_config.hpp"
#include "registers.hpp"

namespace kiwi::board::g474 {

struct EccError {
  bool double_error = false;    // uncorrectable: the read returned wrong bits
  bool parameter_page = false;  // in one of the two parameter pages (page, offset valid)
  std::size_t page = 0;
  std::size_t offset = 0;  // of the double word within its page
};

// FLASH_ECCR as the NMI read it. ADDR_ECC is the double word's offset within
// its bank (dual-bank mode, which the parameter pages need).
constexpr EccError decode_ecc_register(std::uint32_t eccr) {
  EccError error;
  error.double_error = (eccr & (kFlash.ECCR_ECCD.set() | kFlash.ECCR_ECCD2.set())) != 0U;
  const std::uint32_t bank_offset = kFlash.ECCR_ADDR_ECC.extract(eccr) & ~7U;
  const std::uint32_t first = kParameterFirstPage * kFlashPageBytes;
  const bool in_pages = bank_offset >= first && bank_offset < first + 2U * kFlashPageBytes;
  error.parameter_page = error.double_error && kFlash.ECCR_BK_ECC.extract(eccr) == 1U &&
                         kFlash.ECCR_SYSF_ECC.extract(eccr) == 0U && in_pages;
  if (error.parameter_page) {
    error.page = (bank_offset - first) / kFlashPageBytes;
    error.offset = (bank_offset - first) % kFlashPageBytes;
  }
  return error;
}

// What the NMI saw for the parameter flash's reads: set from the NMI, taken
// by the read that caused it.
class FlashReadErrors {
 public:
  // From the NMI. False: an error the drive cannot recover from (elsewhere in
  // flash, or not an ECC error at all).
  bool on_nmi(std::uint32_t eccr) {
    const EccError error = decode_ecc_register(eccr);
    if (!error.parameter_page) {
      return false;
    }
    page_ = error.page;
    offset_ = error.offset;
    pending_ = true;
    return true;
  }

  // After a read of [offset, offset + count) of page: whether a double
  // error in it was seen since. Clears every latched error (a later read
  // would raise its own).
  bool take(std::size_t page, std::size_t offset, std::size_t count) {
    if (!pending_) {
      return false;
    }
    pending_ = false;
    return page_ == page && offset_ + 8U > offset && offset_ < offset + count;
  }

 private:
  volatile bool pending_ = false;
  std::size_t page_ = 0;
  std::size_t offset_ = 0;
};

}  // namespace kiwi::board::g474
