// Parameters: range checks and consistency; the two-slot flash store,
// including a save cut off by power loss at every single byte.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fake_hal.hpp"
#include "kiwi/firmware/crc32.hpp"
#include "kiwi/firmware/parameter_store.hpp"
#include "kiwi/firmware/parameters.hpp"

// CppUTest last: it redefines new.
#include "CppUTest/TestHarness.h"

using kiwi::fakes::FakeFlash;
using kiwi::firmware::ParameterIndex;
using kiwi::firmware::Parameters;
using kiwi::firmware::ParameterStatus;
using kiwi::firmware::ParameterStore;

namespace {

constexpr auto index_of(ParameterIndex index) {
  return static_cast<std::uint8_t>(index);
}

Parameters with_timeout(std::int32_t timeout_ms) {
  Parameters parameters;
  CHECK(parameters.write(index_of(ParameterIndex::command_timeout_ms), timeout_ms * 1000) ==
        ParameterStatus::ok);
  return parameters;
}

std::int32_t timeout_ms_of(const Parameters& parameters) {
  return parameters.milli(ParameterIndex::command_timeout_ms) / 1000;
}

}  // namespace

TEST_GROUP(Parameters){};

TEST(Parameters, StartAtTheTableDefaults) {
  const Parameters parameters;
  LONGS_EQUAL(1, parameters.whole(ParameterIndex::node_id));
  LONGS_EQUAL(100, parameters.whole(ParameterIndex::command_timeout_ms));
  DOUBLES_EQUAL(1.5, parameters.value(ParameterIndex::max_linear_speed_m_s), 1e-6);
  LONGS_EQUAL(100, parameters.whole(ParameterIndex::heartbeat_period_ms));
}

TEST(Parameters, WritesInsideTheRangeAreAccepted) {
  Parameters parameters;
  CHECK(parameters.write(index_of(ParameterIndex::max_linear_speed_m_s), 2500) == ParameterStatus::ok);
  DOUBLES_EQUAL(2.5, parameters.value(ParameterIndex::max_linear_speed_m_s), 1e-6);
  CHECK(parameters.write(index_of(ParameterIndex::node_id), 15000) == ParameterStatus::ok);
  LONGS_EQUAL(15, parameters.whole(ParameterIndex::node_id));
}

TEST(Parameters, WritesOutsideTheRangeAreRefusedAndChangeNothing) {
  Parameters parameters;
  CHECK(parameters.write(index_of(ParameterIndex::node_id), 16000) == ParameterStatus::out_of_range);
  CHECK(parameters.write(index_of(ParameterIndex::command_timeout_ms), 9000) ==
        ParameterStatus::out_of_range);
  CHECK(parameters.write(index_of(ParameterIndex::max_linear_speed_m_s), -1) ==
        ParameterStatus::out_of_range);
  LONGS_EQUAL(1, parameters.whole(ParameterIndex::node_id));
  LONGS_EQUAL(100, parameters.whole(ParameterIndex::command_timeout_ms));
}

TEST(Parameters, IntegerParametersRefuseFractions) {
  Parameters parameters;
  CHECK(parameters.write(index_of(ParameterIndex::node_id), 2500) == ParameterStatus::out_of_range);
  CHECK(parameters.write(index_of(ParameterIndex::command_timeout_ms), 150001) ==
        ParameterStatus::out_of_range);
}

TEST(Parameters, PolarityAndDirectionTakeMinusOneOrPlusOneOnly) {
  Parameters parameters;
  LONGS_EQUAL(1, parameters.sign(ParameterIndex::motor_2_polarity));
  CHECK(parameters.write(index_of(ParameterIndex::motor_2_polarity), 0) == ParameterStatus::out_of_range);
  CHECK(parameters.write(index_of(ParameterIndex::encoder_3_direction), 500) ==
        ParameterStatus::out_of_range);
  CHECK(parameters.write(index_of(ParameterIndex::motor_2_polarity), -1000) == ParameterStatus::ok);
  CHECK(parameters.write(index_of(ParameterIndex::encoder_3_direction), -1000) == ParameterStatus::ok);
  LONGS_EQUAL(-1, parameters.sign(ParameterIndex::motor_2_polarity));
  LONGS_EQUAL(-1, parameters.sign(ParameterIndex::encoder_3_direction));
  LONGS_EQUAL(1, parameters.sign(ParameterIndex::encoder_2_direction));
}

TEST(Parameters, UnknownIndexIsRefused) {
  Parameters parameters;
  CHECK(parameters.write(kiwi::firmware::kParameterCount, 0) == ParameterStatus::unknown_index);
  CHECK(parameters.write(255, 0) == ParameterStatus::unknown_index);
}

TEST(Parameters, InconsistentBusVoltageWindowIsRefused) {
  Parameters parameters;
  CHECK(parameters.write(index_of(ParameterIndex::bus_under_voltage_v), 30000) ==
        ParameterStatus::inconsistent);
  CHECK(parameters.write(index_of(ParameterIndex::bus_over_voltage_v), 9000) ==
        ParameterStatus::inconsistent);
  CHECK(parameters.write(index_of(ParameterIndex::bus_under_voltage_v), 29999) == ParameterStatus::ok);
}

TEST(Parameters, AssignIsAllOrNothing) {
  Parameters parameters;
  Parameters::Values values = parameters.values();
  values[index_of(ParameterIndex::command_timeout_ms)] = 200000;
  values[index_of(ParameterIndex::node_id)] = 99000;  // out of range
  CHECK_FALSE(parameters.assign(values));
  LONGS_EQUAL(100, parameters.whole(ParameterIndex::command_timeout_ms));
  values[index_of(ParameterIndex::node_id)] = 3000;
  CHECK_TRUE(parameters.assign(values));
  LONGS_EQUAL(200, parameters.whole(ParameterIndex::command_timeout_ms));
}

TEST_GROUP(ParameterStore) {
  FakeFlash flash;
};

TEST(ParameterStore, Crc32MatchesTheStandardCheckValue) {
  const char* text = "123456789";
  LONGS_EQUAL(0xCBF43926U, kiwi::firmware::crc32(reinterpret_cast<const std::uint8_t*>(text), 9));
}

TEST(ParameterStore, BlankFlashLoadsNothingAndKeepsDefaults) {
  ParameterStore store(flash);
  Parameters parameters = with_timeout(300);
  CHECK_FALSE(store.load(parameters).loaded);
  LONGS_EQUAL(300, timeout_ms_of(parameters));
}

TEST(ParameterStore, SavedParametersLoadAfterRestart) {
  {
    ParameterStore store(flash);
    Parameters parameters;
    store.load(parameters);
    CHECK_TRUE(store.save(with_timeout(250)));
  }
  ParameterStore restarted(flash);
  Parameters loaded;
  const auto result = restarted.load(loaded);
  CHECK_TRUE(result.loaded);
  LONGS_EQUAL(250, timeout_ms_of(loaded));
}

TEST(ParameterStore, PolarityAndDirectionSurviveARestart) {
  {
    ParameterStore store(flash);
    Parameters parameters;
    store.load(parameters);
    CHECK(parameters.write(index_of(ParameterIndex::motor_3_polarity), -1000) == ParameterStatus::ok);
    CHECK(parameters.write(index_of(ParameterIndex::encoder_1_direction), -1000) == ParameterStatus::ok);
    CHECK_TRUE(store.save(parameters));
  }
  ParameterStore restarted(flash);
  Parameters loaded;
  CHECK_TRUE(restarted.load(loaded).loaded);
  LONGS_EQUAL(-1, loaded.sign(ParameterIndex::motor_3_polarity));
  LONGS_EQUAL(-1, loaded.sign(ParameterIndex::encoder_1_direction));
  LONGS_EQUAL(1, loaded.sign(ParameterIndex::motor_1_polarity));
}

TEST(ParameterStore, SavesAlternatePagesAndTheNewestWins) {
  ParameterStore store(flash);
  Parameters parameters;
  store.load(parameters);
  CHECK_TRUE(store.save(with_timeout(200)));
  CHECK_TRUE(store.save(with_timeout(300)));
  CHECK_TRUE(store.save(with_timeout(400)));
  Parameters::Values values{};
  std::uint32_t sequence_0 = 0;
  std::uint32_t sequence_1 = 0;
  CHECK_TRUE(store.read_record(0, values, sequence_0));
  LONGS_EQUAL(400000, values[index_of(ParameterIndex::command_timeout_ms)]);
  CHECK_TRUE(store.read_record(1, values, sequence_1));
  LONGS_EQUAL(300000, values[index_of(ParameterIndex::command_timeout_ms)]);
  LONGS_EQUAL(sequence_1 + 1, sequence_0);

  ParameterStore restarted(flash);
  Parameters loaded;
  const auto result = restarted.load(loaded);
  LONGS_EQUAL(0, result.page);
  LONGS_EQUAL(400, timeout_ms_of(loaded));
}

TEST(ParameterStore, ACorruptedByteInvalidatesOnlyItsPage) {
  ParameterStore store(flash);
  Parameters parameters;
  store.load(parameters);
  CHECK_TRUE(store.save(with_timeout(200)));  // page 0
  CHECK_TRUE(store.save(with_timeout(300)));  // page 1
  flash.page(1)[20] = static_cast<std::uint8_t>(flash.page(1)[20] ^ 0x01U);
  ParameterStore restarted(flash);
  Parameters loaded;
  const auto result = restarted.load(loaded);
  CHECK_TRUE(result.loaded);
  LONGS_EQUAL(0, result.page);
  LONGS_EQUAL(200, timeout_ms_of(loaded));
}

TEST(ParameterStore, RecordsWithOutOfRangeValuesAreNotTrusted) {
  ParameterStore store(flash);
  Parameters parameters;
  store.load(parameters);
  CHECK_TRUE(store.save(with_timeout(200)));
  // Rewrite page 0 with node id 99 and a valid CRC, as other firmware might.
  auto& page = flash.page(0);
  const std::size_t node_id_at = ParameterStore::kHeaderBytes + 4 * index_of(ParameterIndex::node_id);
  const std::int32_t bad = 99000;
  for (int i = 0; i < 4; ++i) {
    page[node_id_at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(bad >> (8 * i));
  }
  const std::size_t crc_at = ParameterStore::kCrcOffset;
  const std::uint32_t crc = kiwi::firmware::crc32(page.data(), crc_at);
  for (int i = 0; i < 4; ++i) {
    page[crc_at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(crc >> (8 * i));
  }
  ParameterStore restarted(flash);
  Parameters loaded;
  CHECK_FALSE(restarted.load(loaded).loaded);
}

TEST(ParameterStore, FlashTooSmallForARecordRefusesToSave) {
  FakeFlash tiny(64);
  ParameterStore store(tiny);
  Parameters parameters;
  CHECK_FALSE(store.save(parameters));
  CHECK_FALSE(store.load(parameters).loaded);
}

// The core guarantee: cut the power at every byte operation of a save (the
// erase and every programmed byte), restart, and the store holds either the
// old or the new configuration, never neither and never a mix.
TEST(ParameterStore, PowerLossAtEveryByteOfASaveLeavesTheOldOrTheNewConfiguration) {
  // How many byte operations one save takes on this flash.
  std::size_t operations_per_save = 0;
  {
    FakeFlash probe;
    ParameterStore store(probe);
    Parameters parameters;
    store.load(parameters);
    CHECK_TRUE(store.save(with_timeout(200)));
    const std::size_t before = probe.operations();
    CHECK_TRUE(store.save(with_timeout(300)));
    operations_per_save = probe.operations() - before;
  }
  CHECK(operations_per_save == flash.page_size() + ParameterStore::kRecordBytes);

  int saw_old = 0;
  int saw_new = 0;
  for (std::size_t cut = 0; cut <= operations_per_save; ++cut) {
    FakeFlash cut_flash;
    {
      ParameterStore store(cut_flash);
      Parameters parameters;
      store.load(parameters);
      CHECK_TRUE(store.save(with_timeout(200)));  // an older record in the other page
      CHECK_TRUE(store.save(with_timeout(300)));  // the current configuration
      cut_flash.cut_power_after(cut);
      const bool completed = store.save(with_timeout(400));
      CHECK_EQUAL_TEXT(cut == operations_per_save, completed, ("cut at " + std::to_string(cut)).c_str());
    }
    cut_flash.power_on();
    ParameterStore restarted(cut_flash);
    Parameters loaded;
    const auto result = restarted.load(loaded);
    const std::string where = "cut at byte operation " + std::to_string(cut);
    CHECK_TEXT(result.loaded, where.c_str());
    const std::int32_t timeout = timeout_ms_of(loaded);
    CHECK_TEXT(timeout == 300 || timeout == 400, where.c_str());
    if (timeout == 300) {
      ++saw_old;
      // Everything else is the old configuration too, byte for byte.
      CHECK_TEXT(loaded.values() == with_timeout(300).values(), where.c_str());
    } else {
      ++saw_new;
      CHECK_TEXT(loaded.values() == with_timeout(400).values(), where.c_str());
    }
    // And the next save after the restart works and wins.
    CHECK_TEXT(restarted.save(with_timeout(500)), where.c_str());
    ParameterStore again(cut_flash);
    Parameters final_parameters;
    again.load(final_parameters);
    LONGS_EQUAL_TEXT(500, timeout_ms_of(final_parameters), where.c_str());
  }
  // Only the completed save shows the new configuration.
  LONGS_EQUAL(static_cast<long>(operations_per_save), saw_old);
  LONGS_EQUAL(1, saw_new);
}

TEST(ParameterStore, PowerLossDuringTheVeryFirstSaveLeavesDefaults) {
  std::size_t cuts_tested = 0;
  for (std::size_t cut = 0; cut < flash.page_size() + ParameterStore::kRecordBytes; cut += 7) {
    FakeFlash cut_flash;
    {
      ParameterStore store(cut_flash);
      Parameters parameters;
      store.load(parameters);
      cut_flash.cut_power_after(cut);
      CHECK_FALSE(store.save(with_timeout(400)));
    }
    cut_flash.power_on();
    ParameterStore restarted(cut_flash);
    Parameters loaded;
    CHECK_FALSE(restarted.load(loaded).loaded);
    LONGS_EQUAL(100, timeout_ms_of(loaded));
    ++cuts_tested;
  }
  CHECK(cuts_tested > 50);
}
