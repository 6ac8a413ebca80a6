// The tables generated from protocol.json besides the codec: acceptance
// filters per receiving node, the telemetry slot table and the enum names.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <tuple>

#include "kiwi/protocol/frames.hpp"

// CppUTest last: it redefines new.
#include "CppUTest/TestHarness.h"

namespace protocol = kiwi::protocol;
using kiwi::hal::CanFilter;

namespace {

template <typename Filters>
bool accepts(const Filters& filters, std::uint16_t id) {
  for (const CanFilter& filter : filters) {
    if ((id & filter.mask) == (filter.id & filter.mask)) {
      return true;
    }
  }
  return false;
}

// Calls visit(Message{}) for every message of the protocol.
template <typename Visitor>
void for_each_message(Visitor&& visit) {
  std::apply([&](auto... message) { (visit(message), ...); }, protocol::AllMessages{});
}

}  // namespace

TEST_GROUP(ProtocolTables){};

TEST(ProtocolTables, DriveAcceptsEveryFrameOfEveryNodeInTheProtocolBlocks) {
  for_each_message([](auto message) {
    using Message = decltype(message);
    for (std::uint16_t node = protocol::kNodeIdMin; node <= protocol::kNodeIdMax; ++node) {
      CHECK_TRUE(
          accepts(protocol::kDriveAcceptanceFilters, static_cast<std::uint16_t>(Message::kBaseId + node)));
    }
  });
  // CANopen SYNC, EMCY and TIME, PDOs and SDOs lie outside the blocks.
  for (const int foreign : {0x080, 0x081, 0x0FF, 0x180, 0x200, 0x581, 0x601, 0x700, 0x77F}) {
    CHECK_FALSE(accepts(protocol::kDriveAcceptanceFilters, static_cast<std::uint16_t>(foreign)));
  }
}

TEST(ProtocolTables, HostAcceptsItsNodesFramesInTheBlocksOfTheDriveFrames) {
  constexpr std::uint8_t kNode = 3;
  const auto filters = protocol::host_acceptance_filters(kNode);
  std::size_t accepted_kinds = 0;
  for_each_message([&](auto message) {
    using Message = decltype(message);
    // The drive sends from the blocks at 0x100, 0x680 (the capture and the
    // gain upload) and 0x780; the host's own ParameterRequest, CaptureRequest
    // and gain upload frames share them,
    // the commands sit in 0x000.
    const std::uint16_t block = Message::kBaseId & 0x780;
    const bool in_drive_block = block == 0x100 || block == 0x680 || block == 0x780;
    const auto own = static_cast<std::uint16_t>(Message::kBaseId + kNode);
    CHECK_EQUAL(in_drive_block, accepts(filters, own));
    CHECK_FALSE(accepts(filters, static_cast<std::uint16_t>(own + 1)));  // the next node
    accepted_kinds += in_drive_block ? 1U : 0U;
  });
  CHECK_EQUAL(19U, accepted_kinds);  // 7 frames at 0x1x0, 6 at 0x6x0, 6 at 0x7x0
}

TEST(ProtocolTables, PlantAcceptsItsDrivesActuatorFrameOnly) {
  constexpr std::uint8_t kNode = 5;
  const auto filters = protocol::plant_acceptance_filters(kNode);
  for_each_message([&](auto message) {
    using Message = decltype(message);
    const bool actuator = Message::kKind == protocol::MessageKind::hil_actuator;
    CHECK_EQUAL(actuator, accepts(filters, static_cast<std::uint16_t>(Message::kBaseId + kNode)));
  });
  CHECK_FALSE(accepts(filters, static_cast<std::uint16_t>(protocol::HilActuator::kBaseId + kNode + 1)));
}

TEST(ProtocolTables, TelemetrySlotsNumberThePeriodParametersInTableOrder) {
  CHECK_EQUAL(8U, protocol::kTelemetrySlotCount);
  std::size_t next_new_slot = 0;
  for (std::size_t i = 0; i < protocol::kTelemetryFrameCount; ++i) {
    const protocol::TelemetryFrame& frame = protocol::kTelemetryFrames[i];
    bool seen = false;
    for (std::size_t j = 0; j < i; ++j) {
      if (protocol::kTelemetryFrames[j].period == frame.period) {
        CHECK_EQUAL(protocol::kTelemetryFrames[j].slot, frame.slot);  // one schedule per period parameter
        seen = true;
      }
    }
    if (!seen) {
      CHECK_EQUAL(next_new_slot, frame.slot);
      ++next_new_slot;
    }
  }
  CHECK_EQUAL(protocol::kTelemetrySlotCount, next_new_slot);
}

TEST(ProtocolTables, EachPeriodicFrameNamesItsSlotAndPeriod) {
  CHECK_EQUAL(0U, protocol::Heartbeat::kTelemetrySlot);
  CHECK(protocol::Heartbeat::kPeriodParameter == protocol::ParameterIndex::heartbeat_period_ms);
  CHECK_EQUAL(7U, protocol::DiagnosticsBus::kTelemetrySlot);
  CHECK(protocol::DiagnosticsBus::kPeriodParameter == protocol::ParameterIndex::diagnostics_period_ms);
  std::size_t listed = 0;
  for_each_message([&](auto message) {
    using Message = decltype(message);
    if constexpr (requires { Message::kTelemetrySlot; }) {
      bool found = false;
      for (const protocol::TelemetryFrame& frame : protocol::kTelemetryFrames) {
        if (frame.kind == Message::kKind) {
          CHECK_EQUAL(Message::kTelemetrySlot, frame.slot);
          CHECK(Message::kPeriodParameter == frame.period);
          found = true;
        }
      }
      CHECK_TRUE(found);
      ++listed;
    }
  });
  CHECK_EQUAL(protocol::kTelemetryFrameCount, listed);
}

TEST(ProtocolTables, EnumNamesRoundTripAndRejectUnknownText) {
  for (std::uint8_t raw = 0; raw < 8; ++raw) {
    const auto state = static_cast<protocol::DriveState>(raw);
    protocol::DriveState parsed{};
    CHECK_TRUE(protocol::parse(protocol::name_of(state), parsed));
    CHECK(parsed == state);
  }
  CHECK(protocol::name_of(protocol::DriveState::operation_enabled) == "operation_enabled");
  CHECK(protocol::name_of(protocol::ParameterStatus::not_while_enabled) == "not_while_enabled");
  CHECK(protocol::name_of(protocol::DriveMode::open_loop_voltage) == "open_loop_voltage");
  CHECK_TRUE(protocol::name_of(static_cast<protocol::DriveState>(8)).empty());
  protocol::DriveState untouched = protocol::DriveState::fault;
  CHECK_FALSE(protocol::parse("operation-enabled", untouched));
  CHECK(untouched == protocol::DriveState::fault);
}
