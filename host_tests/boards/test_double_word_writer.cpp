// The G474 parameter-flash write path (DoubleWordWriter) on a model of ECC
// flash that refuses to program a double word twice and whose torn double
// words raise the NMI when read, and the firmware's parameter store running on
// top of it (the board's read path: flash_ecc.hpp).
#include <array>
#include <cstdint>
#include <cstring>

#include "kiwi/firmware/parameter_store.hpp"
#include "kiwi/firmware/parameters.hpp"
#include "kiwi/hal/storage.hpp"
#include "nucleo-g474re/board_config.hpp"
#include "nucleo-g474re/double_word_writer.hpp"
#include "nucleo-g474re/flash_ecc.hpp"

// CppUTest last: it redefines new.
#include "CppUTest/TestHarness.h"

namespace {

constexpr std::size_t kPageBytes = 2048;

// Two pages of flash as the STM32G4 programs it: whole aligned double words,
// each once between erases.
class EccFlashModel {
 public:
  EccFlashModel() { erase_all(); }
  void erase_all() {
    bytes_.fill(0xFF);
    programmed_.fill(false);
    torn_.fill(false);
  }
  void erase(std::size_t page) {
    std::memset(bytes_.data() + page * kPageBytes, 0xFF, kPageBytes);
    for (std::size_t i = 0; i < kPageBytes / 8; ++i) {
      programmed_[page * kPageBytes / 8 + i] = false;
      torn_[page * kPageBytes / 8 + i] = false;
    }
  }
  // A power cut while this double word was programmed: its ECC cannot correct it.
  void tear(std::size_t page, std::size_t offset) {
    torn_[(page * kPageBytes + offset) / 8] = true;
    bytes_[page * kPageBytes + offset] ^= 0x81;
  }
  // FLASH_ECCR after a read of [offset, offset + count), as the NMI finds it; 0 if no torn word was read.
  [[nodiscard]] std::uint32_t ecc_register_after_read(std::size_t page, std::size_t offset,
                                                      std::size_t count) const {
    for (std::size_t at = offset & ~std::size_t{7}; at < offset + count; at += 8) {
      if (torn_[(page * kPageBytes + at) / 8]) {
        return ecc_double_error_in_bank_2((kiwi::board::g474::kParameterFirstPage * kPageBytes) +
                                          page * kPageBytes + at);
      }
    }
    return 0;
  }
  static std::uint32_t ecc_double_error_in_bank_2(std::size_t bank_offset) {
    using kiwi::board::g474::kFlash;
    return kFlash.ECCR_ECCD.set() | kFlash.ECCR_BK_ECC.set() |
           kFlash.ECCR_ADDR_ECC(static_cast<std::uint32_t>(bank_offset));
  }
  bool program(std::size_t page, std::size_t offset, const std::uint8_t* bytes) {
    ++programs_;
    if (offset % 8 != 0 || offset + 8 > kPageBytes) {
      return false;
    }
    const std::size_t index = (page * kPageBytes + offset) / 8;
    if (programmed_[index]) {
      ++reprograms_;
      return false;  // PROGERR
    }
    programmed_[index] = true;
    std::memcpy(bytes_.data() + page * kPageBytes + offset, bytes, 8);
    return true;
  }
  [[nodiscard]] const std::uint8_t* page(std::size_t page) const { return bytes_.data() + page * kPageBytes; }
  [[nodiscard]] int programs() const { return programs_; }
  [[nodiscard]] int reprograms() const { return reprograms_; }

 private:
  std::array<std::uint8_t, 2 * kPageBytes> bytes_{};
  std::array<bool, 2 * kPageBytes / 8> programmed_{};
  std::array<bool, 2 * kPageBytes / 8> torn_{};
  int programs_ = 0;
  int reprograms_ = 0;
};

EccFlashModel* g_flash = nullptr;
bool program_into_model(std::size_t page, std::size_t offset, const std::uint8_t* bytes) {
  return g_flash->program(page, offset, bytes);
}
using Writer = kiwi::board::g474::DoubleWordWriter<bool (*)(std::size_t, std::size_t, const std::uint8_t*)>;

// hal::FlashPages as ParameterFlash builds it from the writer, over the model.
class ModelFlashPages final : public kiwi::hal::FlashPages {
 public:
  explicit ModelFlashPages(EccFlashModel& flash) : flash_(flash) {}
  [[nodiscard]] std::size_t page_size() const override { return kPageBytes; }
  bool erase(std::size_t page) override {
    writer_.discard(page);
    flash_.erase(page);
    return true;
  }
  bool write(std::size_t page, std::size_t offset, const std::uint8_t* bytes, std::size_t count) override {
    return writer_.write(page, offset, bytes, count);
  }
  bool read(std::size_t page, std::size_t offset, std::uint8_t* bytes, std::size_t count) const override {
    std::memcpy(bytes, flash_.page(page) + offset, count);
    const std::uint32_t eccr = flash_.ecc_register_after_read(page, offset, count);
    if (eccr != 0 && !errors_.on_nmi(eccr)) {
      FAIL_TEST("a double ECC error in the parameter pages was taken as unrecoverable");
    }
    if (errors_.take(page, offset, count)) {
      return false;
    }
    writer_.overlay(page, offset, bytes, count);
    return true;
  }

 private:
  EccFlashModel& flash_;
  Writer writer_{&program_into_model};
  mutable kiwi::board::g474::FlashReadErrors errors_;  // the board's: set from the NMI
};

std::array<std::uint8_t, 64> counting_bytes() {
  std::array<std::uint8_t, 64> bytes{};
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    bytes[i] = static_cast<std::uint8_t>(i + 1);
  }
  return bytes;
}

}  // namespace

TEST_GROUP(NucleoG474FlashWriter) {
  EccFlashModel flash;
  Writer writer{&program_into_model};
  std::array<std::uint8_t, 64> data = counting_bytes();
  void setup() override {
    g_flash = &flash;
  }
};

TEST(NucleoG474FlashWriter, AlignedWholeDoubleWordsAreProgrammedOnce) {
  CHECK_TRUE(writer.write(0, 16, data.data(), 32));
  LONGS_EQUAL(4, flash.programs());
  MEMCMP_EQUAL(data.data(), flash.page(0) + 16, 32);
}

TEST(NucleoG474FlashWriter, RecordThenCommitWordShareADoubleWordProgrammedLast) {
  // The parameter store: 148 record bytes, then the 4-byte commit word at 148.
  std::array<std::uint8_t, 152> record{};
  for (std::size_t i = 0; i < record.size(); ++i) {
    record[i] = static_cast<std::uint8_t>(i * 7 + 3);
  }
  CHECK_TRUE(writer.write(1, 0, record.data(), 148));
  LONGS_EQUAL(18, flash.programs());  // 144 bytes; the CRC's last 4 wait for the commit word
  CHECK_TRUE(writer.write(1, 148, record.data() + 148, 4));
  LONGS_EQUAL(19, flash.programs());
  LONGS_EQUAL(0, flash.reprograms());
  MEMCMP_EQUAL(record.data(), flash.page(1), record.size());
}

TEST(NucleoG474FlashWriter, PendingBytesAreVisibleToReadsBeforeTheyAreProgrammed) {
  CHECK_TRUE(writer.write(0, 0, data.data(), 12));
  std::array<std::uint8_t, 16> seen{};
  std::memcpy(seen.data(), flash.page(0), seen.size());
  writer.overlay(0, 0, seen.data(), seen.size());
  MEMCMP_EQUAL(data.data(), seen.data(), 12);
  BYTES_EQUAL(0xFF, seen[12]);
}

TEST(NucleoG474FlashWriter, AnUnrelatedWritePadsThePendingBytesWithErasedValue) {
  CHECK_TRUE(writer.write(0, 0, data.data(), 4));
  CHECK_TRUE(writer.write(0, 64, data.data(), 8));
  MEMCMP_EQUAL(data.data(), flash.page(0), 4);
  BYTES_EQUAL(0xFF, flash.page(0)[4]);
  LONGS_EQUAL(0, flash.reprograms());
}

TEST(NucleoG474FlashWriter, AnUnalignedStartThatContinuesNothingIsRefused) {
  CHECK_FALSE(writer.write(0, 4, data.data(), 4));
  LONGS_EQUAL(0, flash.programs());
}

TEST(NucleoG474FlashWriter, EraseDiscardsPendingBytesOfItsPage) {
  CHECK_TRUE(writer.write(0, 0, data.data(), 4));
  writer.discard(0);
  CHECK_TRUE(writer.flush());
  LONGS_EQUAL(0, flash.programs());
}

TEST_GROUP(NucleoG474ParameterFlash) {
  EccFlashModel flash;
  void setup() override {
    g_flash = &flash;
  }
};

TEST(NucleoG474ParameterFlash, TheParameterStoreSavesAndLoadsThroughTheDoubleWordWriter) {
  ModelFlashPages pages(flash);
  kiwi::firmware::ParameterStore store(pages);
  kiwi::firmware::Parameters saved;
  CHECK_TRUE(saved.write(0, 5000) == kiwi::firmware::ParameterStatus::ok);  // node id 5
  CHECK_TRUE(store.save(saved));
  CHECK_TRUE(store.save(saved));  // the second save goes to the other page
  LONGS_EQUAL(0, flash.reprograms());

  ModelFlashPages reopened(flash);
  kiwi::firmware::ParameterStore fresh(reopened);
  kiwi::firmware::Parameters loaded;
  const auto result = fresh.load(loaded);
  CHECK_TRUE(result.loaded);
  LONGS_EQUAL(2, result.sequence);
  CHECK_TRUE(loaded.values() == saved.values());
}

// Two records saved through the board's read and write path, then one of
// their double words torn, as a power cut leaves it.
TEST_GROUP(NucleoG474TornDoubleWord) {
  EccFlashModel flash;
  kiwi::firmware::Parameters first;   // node id 5, saved first (sequence 1)
  kiwi::firmware::Parameters second;  // node id 6, saved onto the other page (sequence 2)
  std::size_t first_page = 0;
  std::size_t second_page = 0;

  void setup() override {
    g_flash = &flash;
    CHECK_TRUE(first.write(0, 5000) == kiwi::firmware::ParameterStatus::ok);
    CHECK_TRUE(second.write(0, 6000) == kiwi::firmware::ParameterStatus::ok);
    ModelFlashPages pages(flash);
    kiwi::firmware::ParameterStore store(pages);
    CHECK_TRUE(store.save(first));
    first_page = flash.page(0)[0] != 0xFF ? 0 : 1;  // the other page is still erased
    second_page = 1 - first_page;
    CHECK_TRUE(store.save(second));
  }

  // What a restarted drive loads; `expected` is the record it must load.
  void check_loads(const kiwi::firmware::Parameters& expected, std::uint32_t sequence) {
    ModelFlashPages pages(flash);
    kiwi::firmware::ParameterStore store(pages);
    kiwi::firmware::Parameters loaded;
    const auto result = store.load(loaded);
    CHECK_TRUE(result.loaded);
    LONGS_EQUAL(sequence, result.sequence);
    CHECK_TRUE(loaded.values() == expected.values());
  }
};

TEST(NucleoG474TornDoubleWord, InTheNewestRecordTheRecordBeforeLoads) {
  flash.tear(second_page, 144);  // the double word of the CRC and the commit word
  check_loads(first, 1);
}

TEST(NucleoG474TornDoubleWord, InTheOlderRecordTheNewestStillLoads) {
  flash.tear(first_page, 0);
  check_loads(second, 2);
}

TEST(NucleoG474TornDoubleWord, TheNextSaveErasesTheTornPageAndLoads) {
  flash.tear(second_page, 8);
  ModelFlashPages pages(flash);
  kiwi::firmware::ParameterStore store(pages);
  kiwi::firmware::Parameters loaded;
  CHECK_TRUE(store.load(loaded).loaded);
  kiwi::firmware::Parameters third;
  CHECK_TRUE(third.write(0, 7000) == kiwi::firmware::ParameterStatus::ok);
  CHECK_TRUE(store.save(third));  // onto the torn page: its erase clears the ECC error
  check_loads(third, 2);
}

TEST_GROUP(NucleoG474FlashEcc){
    static std::uint32_t double_error_at(std::uint32_t page_in_bank_2,
                                         std::uint32_t offset){using kiwi::board::g474::kFlashPageBytes;
return EccFlashModel::ecc_double_error_in_bank_2(page_in_bank_2 * kFlashPageBytes + offset);
}
}
;

TEST(NucleoG474FlashEcc, ADoubleErrorInAParameterPageNamesItsPageAndDoubleWord) {
  using kiwi::board::g474::kParameterFirstPage;
  const auto first = kiwi::board::g474::decode_ecc_register(double_error_at(kParameterFirstPage, 0x18));
  CHECK_TRUE(first.parameter_page);
  LONGS_EQUAL(0, first.page);
  LONGS_EQUAL(0x18, first.offset);
  const auto last = kiwi::board::g474::decode_ecc_register(double_error_at(kParameterFirstPage + 1, 2040));
  CHECK_TRUE(last.parameter_page);
  LONGS_EQUAL(1, last.page);
  LONGS_EQUAL(2040, last.offset);
}

TEST(NucleoG474FlashEcc, ErrorsOutsideTheParameterPagesAreNotRecoverable) {
  using kiwi::board::g474::kFlash;
  using kiwi::board::g474::kParameterFirstPage;
  kiwi::board::g474::FlashReadErrors errors;
  const std::uint32_t in_parameters = double_error_at(kParameterFirstPage, 0);
  CHECK_FALSE(errors.on_nmi(in_parameters & ~kFlash.ECCR_BK_ECC.set()));       // the image, bank 1
  CHECK_FALSE(errors.on_nmi(in_parameters | kFlash.ECCR_SYSF_ECC.set()));      // system memory
  CHECK_FALSE(errors.on_nmi(double_error_at(kParameterFirstPage - 1, 2040)));  // the page before
  CHECK_FALSE(errors.on_nmi(in_parameters & ~kFlash.ECCR_ECCD.set()));         // no ECC error: another NMI
  CHECK_TRUE(errors.on_nmi(in_parameters));
}

TEST(NucleoG474FlashEcc, AnErrorFailsOnlyTheReadItHit) {
  using kiwi::board::g474::kParameterFirstPage;
  kiwi::board::g474::FlashReadErrors errors;
  CHECK_FALSE(errors.take(0, 0, 152));
  CHECK_TRUE(errors.on_nmi(double_error_at(kParameterFirstPage, 144)));
  CHECK_TRUE(errors.take(0, 148, 4));
  CHECK_FALSE(errors.take(0, 148, 4));  // taken once
  CHECK_TRUE(errors.on_nmi(double_error_at(kParameterFirstPage, 144)));
  CHECK_FALSE(errors.take(1, 144, 8));  // the other page
  CHECK_TRUE(errors.on_nmi(double_error_at(kParameterFirstPage, 144)));
  CHECK_FALSE(errors.take(0, 152, 8));  // the next double word
}
