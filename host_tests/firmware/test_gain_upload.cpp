// A gain set uploaded over CAN: the payload's checks, the transfer (CRC,
// resume, version), the store's gain record and its power-loss safety, and
// that the drive runs an uploaded set only from the next enable_operation.
#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "app_test_support.hpp"
#include "fake_controller.hpp"
#include "fake_hal.hpp"
#include "gain_upload_over_can.hpp"
#include "kiwi/control/drive_gains.hpp"
#include "kiwi/firmware/crc32.hpp"
#include "kiwi/firmware/gain_payload.hpp"
#include "kiwi/firmware/gain_selector.hpp"
#include "kiwi/firmware/gain_upload.hpp"
#include "kiwi/firmware/parameter_store.hpp"
#include "kiwi/firmware/winding_constants.hpp"
#include "kiwi/protocol/layout_signature.hpp"

// CppUTest last: it redefines new.
#include "CppUTest/TestHarness.h"

namespace {

using kiwi::fakes::FakeFlash;
using kiwi::firmware::BadInputCounters;
using kiwi::firmware::FrameSender;
using kiwi::firmware::GainPayload;
using kiwi::firmware::GainUpload;
using kiwi::firmware::GainUploadTarget;
using kiwi::firmware::ParameterIndex;
using kiwi::firmware::Parameters;
using kiwi::firmware::ParameterStore;
using kiwi::protocol::GainUploadOperation;
using kiwi::protocol::GainUploadReason;
using kiwi::protocol::GainUploadState;
namespace protocol = kiwi::protocol;
namespace control = kiwi::control;
using kiwi::test::crc_of;
using kiwi::test::frame_of;
using kiwi::test::kFrames;
using kiwi::test::kPayloadBytes;
using kiwi::test::payload_of;
using kiwi::test::put_u32;
using kiwi::test::request_of;
using kiwi::test::transfer_over_can;
using kiwi::test::upload_over_can;

constexpr std::uint32_t kTickPeriodUs = 1000;

// Gains as a host designs them: every gain a distinct value, the
// periods and the resistance of motor 1 as given, the current limits inside
// the drive's over-current trip.
control::ControllerGains<float> gains_for(std::uint32_t period_us, float resistance_ohm = 1.5F) {
  control::ControllerGains<float> gains;
  float next = 0.25F;
  control::visit_fields(gains, [&](const char*, auto& field) {
    if constexpr (std::is_arithmetic_v<std::remove_reference_t<decltype(field)>>) {
      field = next;
      next += 0.125F;
    } else {
      for (Eigen::Index r = 0; r < field.rows(); ++r) {
        for (Eigen::Index c = 0; c < field.cols(); ++c) {
          field(r, c) = next;
          next += 0.125F;
        }
      }
    }
  });
  gains.mimo.ts_s = static_cast<float>(period_us) * 1e-6F;
  gains.pi.ts_s = gains.mimo.ts_s;
  gains.mimo.resistance_ohm(0) = resistance_ohm;
  gains.mimo.current_limit_a = 10.0F;
  gains.pi.current_limit_a = 10.0F;
  return gains;
}

GainPayload payload_for(std::uint32_t period_us, float resistance_ohm = 1.5F) {
  return payload_of(gains_for(period_us, resistance_ohm), period_us);
}

void put_float_value(GainPayload& payload, std::size_t value_index, float value) {
  std::uint32_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  put_u32(&payload[kiwi::firmware::kGainPayloadHeaderBytes + 4 * value_index], bits);
}

}  // namespace

TEST_GROUP(GainPayload){};

TEST(GainPayload, CountIsTheControllerGainsPackedCount) {
  LONGS_EQUAL(control::packed_gain_count(), kiwi::firmware::kGainValueCount);
}

// The signature of the fields as visit_fields() lists them now, walked at run
// time: the compile-time constant must be the same.
TEST(GainPayload, TheLayoutSignatureIsThatOfTheFieldNamesAndSizesInOrder) {
  control::ControllerGains<float> gains;
  protocol::LayoutSignature signature;
  control::visit_fields(gains, [&signature](const char* name, const auto& field) {
    if constexpr (std::is_arithmetic_v<std::remove_cv_t<std::remove_reference_t<decltype(field)>>>) {
      signature.add(name, 1);
    } else {
      signature.add(name, static_cast<std::size_t>(field.size()));
    }
  });
  LONGS_EQUAL(signature.value(), kiwi::firmware::kGainLayoutSignature);
}

TEST(GainPayload, ReorderedOrResizedFieldsHaveAnotherSignature) {
  const auto signature_of = [](std::size_t first_size, bool swapped) {
    protocol::LayoutSignature signature;
    signature.add(swapped ? "pi.ts_s" : "mimo.ts_s", first_size);
    signature.add(swapped ? "mimo.ts_s" : "pi.ts_s", 1);
    return signature.value();
  };
  CHECK(signature_of(1, false) != signature_of(1, true));
  CHECK(signature_of(1, false) != signature_of(3, false));
}

TEST(GainPayload, PeriodValuesAreTheControllersSampleTimes) {
  const GainPayload payload = payload_for(kTickPeriodUs);
  const auto gains = kiwi::firmware::decode_gain_payload<float>(payload);
  DOUBLES_EQUAL(1e-3, gains.mimo.ts_s, 1e-9);
  DOUBLES_EQUAL(1e-3, gains.pi.ts_s, 1e-9);
  DOUBLES_EQUAL(1.5, gains.mimo.resistance_ohm(0), 0.0);
}

TEST(GainPayload, FitsTheDriveItWasDesignedFor) {
  const GainPayload payload = payload_for(kTickPeriodUs);
  CHECK(kiwi::firmware::check_gain_payload(payload.data(), payload.size(), kTickPeriodUs) ==
        GainUploadReason::none);
}

TEST(GainPayload, AnotherFormatVersionIsRefused) {
  GainPayload payload = payload_for(kTickPeriodUs);
  payload[0] = 1;
  CHECK(kiwi::firmware::check_gain_payload(payload.data(), payload.size(), kTickPeriodUs) ==
        GainUploadReason::format_version);
}

TEST(GainPayload, AnotherValueCountIsRefused) {
  GainPayload payload = payload_for(kTickPeriodUs);
  payload[2] = static_cast<std::uint8_t>(payload[2] - 1U);
  CHECK(kiwi::firmware::check_gain_payload(payload.data(), payload.size(), kTickPeriodUs) ==
        GainUploadReason::dimensions);
}

TEST(GainPayload, AShortPayloadIsRefused) {
  const GainPayload payload = payload_for(kTickPeriodUs);
  CHECK(kiwi::firmware::check_gain_payload(payload.data(), payload.size() - 4, kTickPeriodUs) ==
        GainUploadReason::size);
}

TEST(GainPayload, ASetPackedForAnotherFieldLayoutIsRefused) {
  GainPayload payload = payload_for(kTickPeriodUs);
  put_u32(&payload[8], kiwi::firmware::kGainLayoutSignature ^ 0x100U);
  CHECK(kiwi::firmware::check_gain_payload(payload.data(), payload.size(), kTickPeriodUs) ==
        GainUploadReason::layout);
}

TEST(GainPayload, ANonFiniteGainIsRefused) {
  GainPayload payload = payload_for(kTickPeriodUs);
  put_float_value(payload, 100, std::numeric_limits<float>::quiet_NaN());
  CHECK(kiwi::firmware::check_gain_payload(payload.data(), payload.size(), kTickPeriodUs) ==
        GainUploadReason::not_finite);
}

TEST(GainPayload, GainsForAnotherTickRateAreRefused) {
  const GainPayload payload = payload_for(50);
  CHECK(kiwi::firmware::check_gain_payload(payload.data(), payload.size(), kTickPeriodUs) ==
        GainUploadReason::rate_mismatch);
}

TEST(GainPayload, APiPeriodThatDisagreesIsRefused) {
  GainPayload payload = payload_for(kTickPeriodUs);
  put_float_value(payload, kiwi::firmware::kPiPeriodValueIndex, 5e-5F);
  CHECK(kiwi::firmware::check_gain_payload(payload.data(), payload.size(), kTickPeriodUs) ==
        GainUploadReason::rate_mismatch);
}

TEST_GROUP(GainUpload) {
  FakeFlash flash{2048};
  ParameterStore store{flash};
  kiwi::fakes::FakeCan can;
  BadInputCounters bad_input;
  FrameSender out{can, bad_input};
  GainUpload upload{GainUploadTarget{kTickPeriodUs, true}};
  GainPayload payload = payload_for(kTickPeriodUs);

  // A request, and a commit's write as its owner's store job runs it.
  bool ask(const protocol::GainUploadRequest& message, bool power_stage_on = false) {
    const bool accepted = upload.request(message, power_stage_on, false, bad_input, out);
    if (upload.state() == GainUploadState::storing) {
      upload.stored(upload.store(store), out);
    }
    return accepted;
  }
  void begin(const GainPayload& bytes, std::uint32_t crc) {
    CHECK(ask(request_of(GainUploadOperation::begin, static_cast<std::uint16_t>(bytes.size()), crc)));
  }
  void send(const GainPayload& bytes, std::uint16_t from, std::uint16_t to) {
    for (std::uint16_t i = from; i < to; ++i) {
      upload.data(frame_of(bytes, i), bad_input);
    }
  }
  bool upload_all(const GainPayload& bytes, std::uint32_t crc) {
    begin(bytes, crc);
    send(bytes, 0, kFrames);
    return ask(request_of(GainUploadOperation::commit));
  }
  // The upload as a drive started on this flash finds it.
  GainUpload after_restart() {
    GainUpload restarted{GainUploadTarget{kTickPeriodUs, true}};
    ParameterStore reopened{flash};
    Parameters parameters;
    reopened.load(parameters);
    restarted.load(reopened);
    return restarted;
  }
  protocol::GainUploadStatus last_status() {
    for (auto it = can.sent().rbegin(); it != can.sent().rend(); ++it) {
      protocol::GainUploadStatus status;
      if (protocol::decode(*it, status) == protocol::DecodeStatus::ok &&
          (it->id & 0x7F0U) == protocol::GainUploadStatus::kBaseId) {
        return status;
      }
    }
    FAIL("no GainUploadStatus sent");
    return {};
  }
};

TEST(GainUpload, ACompleteUploadIsVerifiedAndStored) {
  CHECK(upload_all(payload, crc_of(payload)));
  CHECK(upload.state() == GainUploadState::stored);
  CHECK(upload.has_stored());
  LONGS_EQUAL(crc_of(payload), upload.stored_crc());
  MEMCMP_EQUAL(payload.data(), upload.payload().data(), payload.size());
  const protocol::GainUploadStatus status = last_status();
  LONGS_EQUAL(static_cast<int>(GainUploadState::stored), status.state);
  CHECK(status.stored);
}

TEST(GainUpload, AnAnswerCarriesTheRequestIdOfTheRequest) {
  protocol::GainUploadRequest status_request = request_of(GainUploadOperation::status);
  status_request.request_id = 9;
  ask(status_request);
  LONGS_EQUAL(9, last_status().request_id);
}

TEST(GainUpload, ACommitIsAnsweredWithItsOwnRequestIdWhenWritten) {
  begin(payload, crc_of(payload));
  send(payload, 0, kFrames);
  protocol::GainUploadRequest commit = request_of(GainUploadOperation::commit);
  commit.request_id = 5;
  upload.request(commit, false, false, bad_input, out);
  protocol::GainUploadRequest status_request = request_of(GainUploadOperation::status);
  status_request.request_id = 6;
  upload.request(status_request, false, true, bad_input, out);  // while it is written
  LONGS_EQUAL(6, last_status().request_id);
  upload.stored(upload.store(store), out);
  LONGS_EQUAL(static_cast<int>(GainUploadState::stored), last_status().state);
  LONGS_EQUAL(5, last_status().request_id);
}

TEST(GainUpload, AWrongCrcIsRefusedCountedAndNotStored) {
  CHECK_FALSE(upload_all(payload, crc_of(payload) ^ 1U));
  CHECK(upload.state() == GainUploadState::refused);
  CHECK(upload.reason() == GainUploadReason::crc_mismatch);
  LONGS_EQUAL(1, upload.refused_count());
  CHECK_FALSE(upload.has_stored());
  std::size_t bytes = 0;
  std::uint32_t crc = 0;
  GainPayload read{};
  CHECK_FALSE(store.load_gains(read.data(), read.size(), bytes, crc));
  LONGS_EQUAL(static_cast<int>(GainUploadReason::crc_mismatch), last_status().reason);
}

TEST(GainUpload, ACorruptedFrameFailsTheCrc) {
  begin(payload, crc_of(payload));
  GainPayload corrupted = payload;
  corrupted[600] ^= 0x10U;
  send(corrupted, 0, kFrames);
  CHECK_FALSE(ask(request_of(GainUploadOperation::commit)));
  CHECK(upload.reason() == GainUploadReason::crc_mismatch);
}

TEST(GainUpload, APartialUploadIsRefusedAsIncomplete) {
  begin(payload, crc_of(payload));
  send(payload, 0, kFrames - 1);
  CHECK_FALSE(ask(request_of(GainUploadOperation::commit)));
  CHECK(upload.reason() == GainUploadReason::incomplete);
  CHECK_FALSE(upload.has_stored());
}

TEST(GainUpload, AfterALostFrameTheStatusSaysWhereToResume) {
  begin(payload, crc_of(payload));
  send(payload, 0, 40);
  send(payload, 41, kFrames);  // frame 40 lost: the rest is ignored
  ask(request_of(GainUploadOperation::status));
  LONGS_EQUAL(40, last_status().next_frame);
  send(payload, last_status().next_frame, kFrames);
  CHECK(ask(request_of(GainUploadOperation::commit)));
  MEMCMP_EQUAL(payload.data(), upload.payload().data(), payload.size());
}

TEST(GainUpload, BeginningTheSameTransferAgainResumesIt) {
  begin(payload, crc_of(payload));
  send(payload, 0, 100);
  begin(payload, crc_of(payload));  // a host that restarted
  LONGS_EQUAL(100, upload.next_frame());
  send(payload, 100, kFrames);
  CHECK(ask(request_of(GainUploadOperation::commit)));
}

TEST(GainUpload, BeginningAnotherTransferStartsFromFrameZero) {
  begin(payload, crc_of(payload));
  send(payload, 0, 100);
  const GainPayload other = payload_for(kTickPeriodUs, 2.5F);
  begin(other, crc_of(other));
  LONGS_EQUAL(0, upload.next_frame());
  send(other, 0, kFrames);
  CHECK(ask(request_of(GainUploadOperation::commit)));
  LONGS_EQUAL(crc_of(other), upload.stored_crc());
}

TEST(GainUpload, AnotherFormatVersionIsRefusedAtCommit) {
  GainPayload version_1 = payload;
  version_1[0] = 1;
  CHECK_FALSE(upload_all(version_1, crc_of(version_1)));
  CHECK(upload.reason() == GainUploadReason::format_version);
}

TEST(GainUpload, ASetOfAnotherFieldLayoutIsRefusedAtCommitAndNotStored) {
  GainPayload reordered = payload;
  put_u32(&reordered[8], kiwi::firmware::kGainLayoutSignature + 1U);
  CHECK_FALSE(upload_all(reordered, crc_of(reordered)));
  CHECK(upload.reason() == GainUploadReason::layout);
  LONGS_EQUAL(static_cast<int>(GainUploadReason::layout), last_status().reason);
  CHECK_FALSE(upload.has_stored());
  std::size_t bytes = 0;
  std::uint32_t crc = 0;
  GainPayload read{};
  CHECK_FALSE(store.load_gains(read.data(), read.size(), bytes, crc));
}

// As firmware with another visit_fields() order would have stored it: the
// drive that starts on it finds no usable set and says why.
TEST(GainUpload, AStoredSetOfAnotherFieldLayoutIsNotLoadedAtStart) {
  GainPayload reordered = payload;
  put_u32(&reordered[8], kiwi::firmware::kGainLayoutSignature + 1U);
  CHECK(store.save_gains(reordered.data(), reordered.size(), crc_of(reordered)));
  GainUpload restarted = after_restart();
  CHECK_FALSE(restarted.has_stored());
  LONGS_EQUAL(0, restarted.stored_crc());
  CHECK(restarted.reason() == GainUploadReason::layout);
  CHECK(restarted.request(request_of(GainUploadOperation::status), false, false, bad_input, out));
  const protocol::GainUploadStatus status = last_status();
  CHECK_FALSE(status.stored);
  LONGS_EQUAL(static_cast<int>(GainUploadReason::layout), status.reason);
}

TEST(GainUpload, GainsForAnotherRateAreRefusedAtCommit) {
  const GainPayload fast = payload_for(50);
  CHECK_FALSE(upload_all(fast, crc_of(fast)));
  CHECK(upload.reason() == GainUploadReason::rate_mismatch);
}

TEST(GainUpload, AControllerWithoutUploadedGainsRefusesTheSet) {
  GainUpload fixed_gains_only{GainUploadTarget{kTickPeriodUs, false}};
  CHECK(fixed_gains_only.request(request_of(GainUploadOperation::begin, kPayloadBytes, crc_of(payload)),
                                 false, false, bad_input, out));
  for (std::uint16_t i = 0; i < kFrames; ++i) {
    fixed_gains_only.data(frame_of(payload, i), bad_input);
  }
  CHECK_FALSE(
      fixed_gains_only.request(request_of(GainUploadOperation::commit), false, false, bad_input, out));
  CHECK(fixed_gains_only.reason() == GainUploadReason::controller);
}

TEST(GainUpload, NothingIsTakenWhileThePowerStageIsOn) {
  CHECK_FALSE(ask(request_of(GainUploadOperation::begin, kPayloadBytes, crc_of(payload)), true));
  CHECK(upload.reason() == GainUploadReason::not_while_enabled);
  begin(payload, crc_of(payload));
  send(payload, 0, kFrames);
  CHECK_FALSE(ask(request_of(GainUploadOperation::commit), true));
  CHECK(upload.reason() == GainUploadReason::not_while_enabled);
  LONGS_EQUAL(2, upload.refused_count());
  LONGS_EQUAL(2, bad_input.wrong_state);
}

TEST(GainUpload, AnotherSlotIsRefused) {
  CHECK_FALSE(ask(request_of(GainUploadOperation::begin, kPayloadBytes, crc_of(payload), 1)));
  CHECK(upload.reason() == GainUploadReason::slot);
}

TEST(GainUpload, DataWithoutATransferIsCounted) {
  CHECK_FALSE(upload.data(frame_of(payload, 0), bad_input));
  LONGS_EQUAL(1, bad_input.wrong_state);
  CHECK_FALSE(ask(request_of(GainUploadOperation::commit)));
  CHECK(upload.reason() == GainUploadReason::no_transfer);
}

TEST(GainUpload, ARefusedUploadLeavesTheStoredSetInUse) {
  CHECK(upload_all(payload, crc_of(payload)));
  const GainPayload other = payload_for(kTickPeriodUs, 2.5F);
  CHECK_FALSE(upload_all(other, crc_of(other) + 1U));
  LONGS_EQUAL(crc_of(payload), upload.stored_crc());
  GainUpload restarted = after_restart();
  CHECK(restarted.has_stored());
  LONGS_EQUAL(crc_of(payload), restarted.stored_crc());
}

TEST_GROUP(GainStore) {
  FakeFlash flash{2048};
  GainPayload payload = payload_for(kTickPeriodUs);

  static bool loads(ParameterStore & store, GainPayload & read, std::uint32_t & crc) {
    std::size_t bytes = 0;
    return store.load_gains(read.data(), read.size(), bytes, crc) && bytes == read.size();
  }
  // A flash whose newest page holds `gains` (and the default parameters).
  static FakeFlash holding(const GainPayload& gains) {
    FakeFlash pages{2048};
    ParameterStore store{pages};
    CHECK(store.save_gains(gains.data(), gains.size(), crc_of(gains)));
    return pages;
  }
  // The store of a drive started on `pages`.
  static ParameterStore reopened(FakeFlash & pages) {
    ParameterStore store{pages};
    Parameters parameters;
    CHECK(store.load(parameters).loaded);
    return store;
  }
  // The set a drive finds in `pages` when it starts: its bytes into `read`, its CRC.
  static std::uint32_t stored_after_restart(FakeFlash & pages, GainPayload & read) {
    ParameterStore reopened{pages};
    Parameters parameters;
    CHECK(reopened.load(parameters).loaded);
    std::uint32_t crc = 0;
    CHECK(loads(reopened, read, crc));
    return crc;
  }
};

TEST(GainStore, AStoredSetReadsBackAfterARestart) {
  ParameterStore store{flash};
  CHECK(store.save_gains(payload.data(), payload.size(), crc_of(payload)));
  GainPayload read{};
  LONGS_EQUAL(crc_of(payload), stored_after_restart(flash, read));
  MEMCMP_EQUAL(payload.data(), read.data(), payload.size());
}

TEST(GainStore, AGainSetThatDoesNotReadBackIsNotCommitted) {
  ParameterStore store{flash};
  CHECK(store.save_gains(payload.data(), payload.size(), crc_of(payload)));
  const GainPayload other = payload_for(kTickPeriodUs, 2.5F);
  flash.wear_out_byte(ParameterStore::kGainRecordOffset + ParameterStore::kGainHeaderBytes + 600);
  CHECK_FALSE(store.save_gains(other.data(), other.size(), crc_of(other)));
  GainPayload read{};
  LONGS_EQUAL(crc_of(payload), stored_after_restart(flash, read));  // the previous set, whole
}

TEST(GainStore, StoringGainsKeepsTheSavedParameterValues) {
  ParameterStore store{flash};
  Parameters parameters;
  CHECK(parameters.write(static_cast<std::uint8_t>(ParameterIndex::command_timeout_ms), 250000) ==
        kiwi::firmware::ParameterStatus::ok);
  CHECK(store.save(parameters));
  // A write not saved stays out of flash.
  CHECK(parameters.write(static_cast<std::uint8_t>(ParameterIndex::command_timeout_ms), 300000) ==
        kiwi::firmware::ParameterStatus::ok);
  CHECK(store.save_gains(payload.data(), payload.size(), crc_of(payload)));
  ParameterStore reopened{flash};
  Parameters loaded;
  reopened.load(loaded);
  LONGS_EQUAL(250000, loaded.milli(ParameterIndex::command_timeout_ms));
}

TEST(GainStore, SavingParametersKeepsTheGainSet) {
  ParameterStore store{flash};
  CHECK(store.save_gains(payload.data(), payload.size(), crc_of(payload)));
  Parameters parameters;
  CHECK(store.save(parameters));
  CHECK(store.save(parameters));  // the copy of a copy
  ParameterStore reopened{flash};
  Parameters loaded;
  reopened.load(loaded);
  GainPayload read{};
  std::uint32_t crc = 0;
  CHECK(loads(reopened, read, crc));
  MEMCMP_EQUAL(payload.data(), read.data(), payload.size());
}

TEST(GainStore, APowerCutAnywhereInAGainSaveLeavesTheOldSetOrTheNew) {
  const GainPayload other = payload_for(kTickPeriodUs, 2.5F);
  const FakeFlash holding_first = holding(payload);
  // The byte operations of the save under test (an erase of the page and
  // every write), counted on the flash it starts from.
  FakeFlash probe = holding_first;
  const std::size_t before = probe.operations();
  CHECK(reopened(probe).save_gains(other.data(), other.size(), crc_of(other)));
  const std::size_t operations = probe.operations() - before;
  CHECK(operations > probe.page_size());
  for (std::size_t cut = 0; cut <= operations; ++cut) {
    FakeFlash cut_flash = holding_first;
    ParameterStore store = reopened(cut_flash);
    cut_flash.cut_power_after(cut);
    CHECK(store.save_gains(other.data(), other.size(), crc_of(other)) == (cut == operations));
    cut_flash.power_on();
    GainPayload read{};
    const std::uint32_t crc = stored_after_restart(cut_flash, read);
    // The old set up to the last operation, the new one once it is done.
    const GainPayload& expected = cut < operations ? payload : other;
    if (crc != crc_of(expected)) {
      FAIL_TEST(("power cut after " + std::to_string(cut) + " of " + std::to_string(operations) +
                 " operations: not the expected set")
                    .c_str());
    }
    MEMCMP_EQUAL(expected.data(), read.data(), expected.size());
  }
}

TEST(GainStore, APowerCutAnywhereInAParameterSaveKeepsTheGainSet) {
  Parameters changed;
  CHECK(changed.write(static_cast<std::uint8_t>(ParameterIndex::command_timeout_ms), 250000) ==
        kiwi::firmware::ParameterStatus::ok);
  const std::int32_t old_timeout = Parameters{}.milli(ParameterIndex::command_timeout_ms);
  const FakeFlash holding_gains = holding(payload);
  // The operations of a parameter save that copies the stored gains.
  FakeFlash probe = holding_gains;
  const std::size_t before = probe.operations();
  CHECK(reopened(probe).save(changed));
  const std::size_t operations = probe.operations() - before;
  CHECK(operations > probe.page_size() + payload.size());  // the gain record was copied
  for (std::size_t cut = 0; cut <= operations; ++cut) {
    FakeFlash cut_flash = holding_gains;
    ParameterStore store = reopened(cut_flash);
    cut_flash.cut_power_after(cut);
    CHECK(store.save(changed) == (cut == operations));
    cut_flash.power_on();
    ParameterStore restarted{cut_flash};
    Parameters loaded;
    CHECK(restarted.load(loaded).loaded);
    // The old parameters up to the last operation, the new ones once done;
    // the same gain set with either.
    const std::int32_t expected_timeout = cut < operations ? old_timeout : 250000;
    GainPayload read{};
    std::uint32_t crc = 0;
    if (loaded.milli(ParameterIndex::command_timeout_ms) != expected_timeout ||
        !loads(restarted, read, crc) || crc != crc_of(payload)) {
      FAIL_TEST(("power cut after " + std::to_string(cut) + " of " + std::to_string(operations) +
                 " operations: not the expected parameters with the gain set")
                    .c_str());
    }
    MEMCMP_EQUAL(payload.data(), read.data(), payload.size());
  }
}

TEST(GainStore, PagesWithoutRoomStoreNoGains) {
  FakeFlash small{256};
  ParameterStore store{small};
  CHECK_FALSE(store.save_gains(payload.data(), payload.size(), crc_of(payload)));
  Parameters parameters;
  CHECK(store.save(parameters));
}

namespace {

// A controller built from ControllerGains, as the real ones are: it keeps the
// resistance of motor 1 it was built with, so a test sees which set runs.
class FakeGainsController : public kiwi::fakes::FakeController {
 public:
  FakeGainsController() = default;
  explicit FakeGainsController(const control::ControllerGains<float>& gains)
      : built_with_resistance_ohm(gains.mimo.resistance_ohm(0)) {}
  float built_with_resistance_ohm = -1.0F;  // -1: the compiled-in set
};

using Harness = kiwi::test::AppHarness<FakeGainsController>;

}  // namespace

// The selector alone, with nothing stored: the compiled-in sets only.
TEST_GROUP(GainSelector){};

TEST(GainSelector, ControllersBuiltFromGainsTakeUploadedSets) {
  CHECK(kiwi::firmware::GainSelector<FakeGainsController>::kTakesUploadedGains);
  CHECK_FALSE(kiwi::firmware::GainSelector<kiwi::fakes::FakeController>::kTakesUploadedGains);
}

TEST(GainSelector, TheUploadSlotWithNothingStoredIsRefused) {
  FakeGainsController controller;
  kiwi::firmware::GainSelector<FakeGainsController> selector(controller);
  CHECK_FALSE(selector.select(controller, GainUpload::kSlot, false));
  CHECK_FALSE(selector.running_uploaded());
  DOUBLES_EQUAL(-1.0, controller.built_with_resistance_ohm, 0.0);
}

TEST(GainSelector, AControllerWithOneCompiledInSetHasOnlySetZero) {
  kiwi::fakes::FakeController controller;
  kiwi::firmware::GainSelector<kiwi::fakes::FakeController> selector(controller);
  CHECK(selector.select(controller, 0, false));
  CHECK_FALSE(selector.select(controller, 1, false));
  CHECK_FALSE(selector.select(controller, GainUpload::kSlot, true));
}

namespace {

protocol::GainUploadStatus last_status(Harness& h) {
  protocol::GainUploadStatus status;
  CHECK_TEXT(h.last_sent(status), "no GainUploadStatus sent");
  return status;
}

// An enable from switch on disabled stops in switched_on, the compiled-in set untouched.
void check_enable_refused_on_compiled_set(Harness& h) {
  h.command(kiwi::firmware::StateCommandCode::shutdown);
  h.command(kiwi::firmware::StateCommandCode::switch_on);
  h.command(kiwi::firmware::StateCommandCode::enable_operation);
  CHECK(h.app().state() == kiwi::firmware::DriveState::switched_on);
  DOUBLES_EQUAL(-1.0, h.controller.built_with_resistance_ohm, 0.0);
}

void select_gain_set(Harness& h, int gain_set) {
  CHECK(h.parameter(protocol::ParameterOperation::write, ParameterIndex::gain_set, gain_set * 1000).status ==
        static_cast<std::uint8_t>(kiwi::firmware::ParameterStatus::ok));
}

}  // namespace

TEST_GROUP(GainUploadInTheDrive) {
  Harness h;
  GainPayload payload = payload_for(kTickPeriodUs, 4.25F);
};

TEST(GainUploadInTheDrive, TheUploadedSetRunsFromTheNextEnable) {
  select_gain_set(h, GainUpload::kSlot);
  upload_over_can(h, payload, crc_of(payload));
  CHECK(h.app().gains().upload().has_stored());
  DOUBLES_EQUAL(-1.0, h.controller.built_with_resistance_ohm, 0.0);  // stored, not running
  h.enable();
  DOUBLES_EQUAL(4.25, h.controller.built_with_resistance_ohm, 0.0);
  CHECK(h.app().gains().running_uploaded());
  protocol::GainSetInUse in_use;
  CHECK(h.last_sent(in_use));
  LONGS_EQUAL(GainUpload::kSlot, in_use.gain_set);
  CHECK(in_use.uploaded);
  LONGS_EQUAL(crc_of(payload), in_use.payload_crc);
}

// The current-sense checks compare the winding with the motor constants of
// the set the controller runs: an uploaded set designed from an identified
// file carries that robot's R and k_e per wheel.
TEST(GainUploadInTheDrive, TheWindingChecksTakeTheMotorConstantsOfTheSetInUse) {
  const kiwi::firmware::AppConfig started_with =
      kiwi::firmware::app_config_from(kiwi::model::ethon_paper_parameters(), {kTickPeriodUs, 1, 0});
  Harness drive{started_with};
  select_gain_set(drive, GainUpload::kSlot);
  upload_over_can(drive, payload, crc_of(payload));
  const auto uploaded = kiwi::firmware::decode_gain_payload<float>(payload).mimo;
  drive.enable();
  CHECK(drive.app().gains().running_uploaded());
  const kiwi::firmware::WindingConstants& in_use = drive.app().tick().winding_constants();
  DOUBLES_EQUAL(4.25, in_use.resistance_ohm[0], 0.0);
  for (std::size_t w = 0; w < 3; ++w) {
    const auto i = static_cast<Eigen::Index>(w);
    DOUBLES_EQUAL(uploaded.resistance_ohm(i), in_use.resistance_ohm[w], 0.0);
    DOUBLES_EQUAL(uploaded.back_emf_v_per_rad_s(i), in_use.back_emf_v_per_rad_s[w], 0.0);
  }
  // The compiled-in set: the constants the drive started with.
  drive.command(kiwi::firmware::StateCommandCode::disable_operation);
  select_gain_set(drive, 0);
  drive.command(kiwi::firmware::StateCommandCode::enable_operation);
  CHECK(drive.app().state() == kiwi::firmware::DriveState::operation_enabled);
  for (std::size_t w = 0; w < 3; ++w) {
    DOUBLES_EQUAL(started_with.motor_constants.resistance_ohm[w], in_use.resistance_ohm[w], 0.0);
    DOUBLES_EQUAL(started_with.motor_constants.back_emf_v_per_rad_s[w], in_use.back_emf_v_per_rad_s[w], 0.0);
  }
}

TEST(GainUploadInTheDrive, AnUploadWhileEnabledChangesNothingInMotion) {
  select_gain_set(h, GainUpload::kSlot);
  upload_over_can(h, payload, crc_of(payload));
  h.enable();
  const GainPayload other = payload_for(kTickPeriodUs, 9.0F);
  h.deliver(request_of(GainUploadOperation::begin, kPayloadBytes, crc_of(other)));
  h.app().poll_can();
  CHECK(h.app().gains().upload().reason() == GainUploadReason::not_while_enabled);
  upload_over_can(h, other, crc_of(other));
  h.tick(10);
  DOUBLES_EQUAL(4.25, h.controller.built_with_resistance_ohm, 0.0);
  LONGS_EQUAL(crc_of(payload), h.app().gains().upload().stored_crc());
}

TEST(GainUploadInTheDrive, TheCompiledInSetComesBackWhenSelected) {
  select_gain_set(h, GainUpload::kSlot);
  upload_over_can(h, payload, crc_of(payload));
  h.enable();
  h.command(kiwi::firmware::StateCommandCode::disable_operation);
  select_gain_set(h, 0);
  h.command(kiwi::firmware::StateCommandCode::enable_operation);
  CHECK(h.app().state() == kiwi::firmware::DriveState::operation_enabled);
  DOUBLES_EQUAL(-1.0, h.controller.built_with_resistance_ohm, 0.0);
  CHECK_FALSE(h.app().gains().running_uploaded());
}

TEST(GainUploadInTheDrive, EnablingTheUploadSlotWithNothingStoredIsRefused) {
  select_gain_set(h, GainUpload::kSlot);
  h.command(kiwi::firmware::StateCommandCode::shutdown);
  h.command(kiwi::firmware::StateCommandCode::switch_on);
  h.fake.can.sent().clear();
  h.command(kiwi::firmware::StateCommandCode::enable_operation);
  CHECK(h.app().state() == kiwi::firmware::DriveState::switched_on);
  const protocol::GainUploadStatus why = last_status(h);  // says why: nothing stored
  CHECK_FALSE(why.stored);
  LONGS_EQUAL(0, why.request_id);
}

TEST(GainUploadInTheDrive, ARefusedUploadIsNeverApplied) {
  select_gain_set(h, GainUpload::kSlot);
  upload_over_can(h, payload, crc_of(payload) ^ 0x80U);
  CHECK_FALSE(h.app().gains().upload().has_stored());
  check_enable_refused_on_compiled_set(h);
}

TEST(GainUploadInTheDrive, TheStoredSetSurvivesARestart) {
  select_gain_set(h, GainUpload::kSlot);
  CHECK(h.parameter(protocol::ParameterOperation::save, ParameterIndex::gain_set).status ==
        static_cast<std::uint8_t>(kiwi::firmware::ParameterStatus::ok));
  upload_over_can(h, payload, crc_of(payload));
  h.restart();
  CHECK(h.app().gains().upload().has_stored());
  h.enable();
  DOUBLES_EQUAL(4.25, h.controller.built_with_resistance_ohm, 0.0);
}

TEST(GainUploadInTheDrive, AStoredSetOfAnotherFieldLayoutIsNeverRunAfterARestart) {
  select_gain_set(h, GainUpload::kSlot);
  CHECK(h.parameter(protocol::ParameterOperation::save, ParameterIndex::gain_set).status ==
        static_cast<std::uint8_t>(kiwi::firmware::ParameterStatus::ok));
  GainPayload reordered = payload;
  put_u32(&reordered[8], kiwi::firmware::kGainLayoutSignature ^ 0x8000U);
  {
    ParameterStore store{h.fake.flash};
    Parameters parameters;
    store.load(parameters);
    CHECK(store.save_gains(reordered.data(), reordered.size(), crc_of(reordered)));
  }
  h.restart();
  CHECK_FALSE(h.app().gains().upload().has_stored());
  check_enable_refused_on_compiled_set(h);
}

TEST(GainUploadInTheDrive, TheCommitIsWrittenInTheMainLoopAndAnsweredAfter) {
  transfer_over_can(h, payload, crc_of(payload));
  const int erases_before = h.fake.flash.erase_count();
  h.fake.can.sent().clear();
  h.deliver(request_of(GainUploadOperation::commit));
  h.app().poll_can();
  LONGS_EQUAL(erases_before, h.fake.flash.erase_count());  // not in the CAN poll (the tick interrupt)
  LONGS_EQUAL(0, h.count_sent<protocol::GainUploadStatus>());
  h.app().run_background();
  LONGS_EQUAL(erases_before + 1, h.fake.flash.erase_count());
  LONGS_EQUAL(0, h.count_sent<protocol::GainUploadStatus>());
  h.app().poll_can();
  const protocol::GainUploadStatus status = last_status(h);
  LONGS_EQUAL(static_cast<int>(GainUploadState::stored), status.state);
  CHECK(status.stored);
}

TEST(GainUploadInTheDrive, NothingIsEnabledOrChangedWhileAWriteIsPending) {
  select_gain_set(h, GainUpload::kSlot);
  transfer_over_can(h, payload, crc_of(payload));
  h.deliver(request_of(GainUploadOperation::commit));
  h.app().poll_can();
  const auto wrong_state_before = h.app().bad_input().wrong_state;
  h.command(kiwi::firmware::StateCommandCode::shutdown);
  h.command(kiwi::firmware::StateCommandCode::switch_on);
  h.command(kiwi::firmware::StateCommandCode::enable_operation);
  CHECK(h.app().state() == kiwi::firmware::DriveState::switched_on);
  LONGS_EQUAL(static_cast<int>(kiwi::firmware::ParameterStatus::busy),
              h.request_parameter(protocol::ParameterOperation::write, ParameterIndex::gain_set).status);
  LONGS_EQUAL(wrong_state_before + 2, h.app().bad_input().wrong_state);
  h.app().run_background();
  h.app().poll_can();
  h.command(kiwi::firmware::StateCommandCode::enable_operation);
  CHECK(h.app().state() == kiwi::firmware::DriveState::operation_enabled);
  DOUBLES_EQUAL(4.25, h.controller.built_with_resistance_ohm, 0.0);
}

TEST(GainUploadInTheDrive, ARepeatedCommitIsAnsweredStoredAgain) {
  upload_over_can(h, payload, crc_of(payload));
  const std::uint8_t refused = h.app().gains().upload().refused_count();
  h.deliver(request_of(GainUploadOperation::commit));  // its answer was lost
  h.app().poll_can();
  LONGS_EQUAL(static_cast<int>(GainUploadState::stored), last_status(h).state);
  LONGS_EQUAL(refused, h.app().gains().upload().refused_count());
}

TEST(GainUploadInTheDrive, ACurrentLimitAboveTheOverCurrentTripIsRefused) {
  control::ControllerGains<float> gains = gains_for(kTickPeriodUs);
  gains.mimo.current_limit_a = 20.0F;  // the trip is at 15 A
  const GainPayload too_strong = payload_of(gains, kTickPeriodUs);
  upload_over_can(h, too_strong, crc_of(too_strong));
  const protocol::GainUploadStatus status = last_status(h);
  LONGS_EQUAL(static_cast<int>(GainUploadState::refused), status.state);
  LONGS_EQUAL(static_cast<int>(GainUploadReason::out_of_limits), status.reason);
  CHECK_FALSE(h.app().gains().upload().has_stored());
}

TEST(GainUploadInTheDrive, ANegativeResistanceIsRefused) {
  const GainPayload inverted = payload_for(kTickPeriodUs, -1.5F);  // would invert the voltage clamp
  upload_over_can(h, inverted, crc_of(inverted));
  LONGS_EQUAL(static_cast<int>(GainUploadReason::out_of_limits), last_status(h).reason);
  CHECK_FALSE(h.app().gains().upload().has_stored());
}
