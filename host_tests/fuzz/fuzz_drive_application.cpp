// libFuzzer target: the drive application's CAN dispatcher, state machine and
// parameter read/write handler (firmware/app DriveApplication) on fake
// hardware (host_tests/firmware/fakes) with a fake controller, fed arbitrary
// sequences of raw frames, well-formed messages, state commands and ticks.
// Properties (bad input and access):
//  - every frame the drive accepts (counts as no bad input) is one the
//    committed DBC describes, read here from kiwidrive.dbc itself: a message
//    the Drive receives, for the drive's node id, with the DBC length and
//    every signal inside its DBC range;
//  - a frame for another node id changes nothing (state, mode, parameters);
//  - the drive reaches operation enabled only from switched on by an accepted
//    enable_operation command, switched on only by switch_on or
//    disable_operation, ready to switch on only by shutdown; ticks never move
//    it into those states;
//  - after a tick outside the power-stage states the PWM duties are zero;
//  - parameter writes, saves and restores while the power stage is on, and
//    writes outside the range or inconsistent, are refused and change nothing
//    (values, flash); accepted writes change exactly their own value;
//  - every frame the drive sends is a DBC message transmitted by the Drive,
//    with the DBC length.
#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "fake_controller.hpp"
#include "fake_hal.hpp"
#include "fuzz_support.hpp"
#include "kiwi/board/hil_board.hpp"
#include "kiwi/firmware/drive_application.hpp"
#include "kiwi/model/builtin_parameters.hpp"
#include "kiwi/protocol/frames.hpp"

namespace {

namespace protocol = kiwi::protocol;
namespace firmware = kiwi::firmware;
using firmware::DriveState;
using kiwi::fuzz::ByteReader;

// ---------------------------------------------------------------- the DBC

struct DbcSignal {
  unsigned start = 0;
  unsigned length = 0;
  bool is_signed = false;
  std::int64_t raw_min = 0;
  std::int64_t raw_max = 0;
  bool drive_receives = false;
};

struct DbcMessage {
  unsigned length = 0;
  std::string transmitter;
  std::vector<DbcSignal> signals;
};

// Messages by identifier base (the DBC is written for node id 1).
std::map<unsigned, DbcMessage> read_dbc() {
  std::map<unsigned, DbcMessage> messages;
  std::ifstream file(KIWI_DBC_PATH);
  FUZZ_CHECK(file.good());
  std::string line;
  DbcMessage* current = nullptr;
  while (std::getline(file, line)) {
    std::istringstream in(line);
    std::string keyword;
    in >> keyword;
    if (keyword == "BO_") {
      unsigned id = 0;
      std::string name;
      DbcMessage message;
      in >> id >> name >> message.length >> message.transmitter;
      current = &(messages[id & 0x7F0U] = message);
    } else if (keyword == "SG_" && current != nullptr) {
      // SG_ name : start|length@1+ (factor,offset) [min|max] "unit" receivers
      std::string name, colon, layout, scaling, range, unit, receivers;
      in >> name >> colon >> layout >> scaling >> range >> unit >> receivers;
      DbcSignal signal;
      char bar = 0, at = 0, order = 0, sign = 0;
      std::istringstream(layout) >> signal.start >> bar >> signal.length >> at >> order >> sign;
      signal.is_signed = sign == '-';
      double factor = 1.0, offset = 0.0, minimum = 0.0, maximum = 0.0;
      char c = 0;
      std::istringstream(scaling) >> c >> factor >> c >> offset;
      std::istringstream(range) >> c >> minimum >> c >> maximum;
      signal.raw_min = std::llround((minimum - offset) / factor);
      signal.raw_max = std::llround((maximum - offset) / factor);
      signal.drive_receives = receivers.find("Drive") != std::string::npos;
      current->signals.push_back(signal);
    }
  }
  FUZZ_CHECK(messages.size() >= 10);
  return messages;
}

const std::map<unsigned, DbcMessage>& dbc() {
  static const std::map<unsigned, DbcMessage> messages = read_dbc();
  return messages;
}

std::int64_t raw_of(const kiwi::hal::CanFrame& frame, const DbcSignal& signal) {
  std::uint64_t bits = 0;
  for (unsigned i = 0; i < signal.length; ++i) {
    const unsigned bit = signal.start + i;
    bits |= static_cast<std::uint64_t>((frame.data[bit / 8U] >> (bit % 8U)) & 1U) << i;
  }
  if (signal.is_signed && ((bits >> (signal.length - 1U)) & 1U) != 0U) {
    bits |= ~std::uint64_t{0} << signal.length;
  }
  return static_cast<std::int64_t>(bits);
}

bool dbc_describes_received(const kiwi::hal::CanFrame& frame, std::uint8_t node_id) {
  const auto found = dbc().find(frame.id & 0x7F0U);
  if (found == dbc().end() || (frame.id & 0x00FU) != node_id || frame.length != found->second.length) {
    return false;
  }
  for (const auto& signal : found->second.signals) {
    const std::int64_t raw = raw_of(frame, signal);
    if (!signal.drive_receives || raw < signal.raw_min || raw > signal.raw_max) {
      return false;
    }
  }
  return true;
}

void check_sent(const kiwi::hal::CanFrame& frame) {
  const auto found = dbc().find(frame.id & 0x7F0U);
  FUZZ_CHECK(found != dbc().end());
  FUZZ_CHECK(found->second.transmitter == "Drive");
  FUZZ_CHECK(frame.length == found->second.length);
}

// ---------------------------------------------------------------- the drive

using Application = firmware::DriveApplication<kiwi::fakes::FakeController>;

firmware::AppConfig config_for() {
  return firmware::app_config_from(kiwi::model::ethon_paper_parameters(), {1000, 1, 0});
}

bool power_stage_state(DriveState state) {
  return state == DriveState::operation_enabled || state == DriveState::quick_stop_active ||
         state == DriveState::fault_reaction_active;
}

struct Snapshot {
  DriveState state;
  protocol::DriveMode mode;
  firmware::Parameters::Values values;
  std::uint8_t node_id;
  std::uint16_t bad_input_total;
  std::array<std::vector<std::uint8_t>, 2> flash;
  bool storing;  // a flash write pending: every parameter change is refused (busy)
};

Snapshot snapshot(const Application& app, kiwi::fakes::FakeBoard& fake) {
  return Snapshot{app.state(),
                  app.mode(),
                  app.parameters().values(),
                  app.node_id(),
                  app.bad_input().total(),
                  {fake.flash.page(0), fake.flash.page(1)},
                  app.storing()};
}

template <typename Message>
void fill_fields(ByteReader& input, Message& message) {
  protocol::for_each_signal(message, [&](const protocol::SignalSpec& spec, auto& field) {
    using Field = std::remove_cvref_t<decltype(field)>;
    if constexpr (std::is_same_v<Field, float>) {
      // Mostly in range: a raw value inside the signal's limits.
      const auto span = static_cast<std::uint64_t>(spec.raw_max - spec.raw_min);
      const std::uint64_t pick = input.value<std::uint32_t>() % (span + 1U);
      field = protocol::raw_to_physical(spec, spec.raw_min + static_cast<std::int64_t>(pick));
    } else if constexpr (std::is_same_v<Field, bool>) {
      field = (input.byte() & 1U) != 0U;
    } else {
      field = input.value<Field>();
    }
  });
}

template <std::size_t... I>
void encode_message_at(std::size_t index, ByteReader& input, std::uint8_t node_id, kiwi::hal::CanFrame& frame,
                       std::index_sequence<I...>) {
  (
      [&] {
        if (index == I) {
          std::tuple_element_t<I, protocol::AllMessages> message{};
          fill_fields(input, message);
          protocol::encode(message, node_id, frame);
        }
      }(),
      ...);
}

// The frame's StateCommand code, when it is an accepted-looking StateCommand.
std::optional<protocol::StateCommandCode> state_command_of(const kiwi::hal::CanFrame& frame) {
  if ((frame.id & 0x7F0U) != protocol::StateCommand::kBaseId) {
    return std::nullopt;
  }
  protocol::StateCommand message;
  if (protocol::decode(frame, message) != protocol::DecodeStatus::ok) {
    return std::nullopt;
  }
  return static_cast<protocol::StateCommandCode>(message.command);
}

void check_frame_effects(const Snapshot& before, const Snapshot& after, const kiwi::hal::CanFrame& frame) {
  const bool accepted = after.bad_input_total == before.bad_input_total;
  if (accepted) {
    FUZZ_CHECK(dbc_describes_received(frame, before.node_id));
  }
  const bool for_us = (frame.id & 0x00FU) == before.node_id;
  if (!for_us) {
    FUZZ_CHECK(after.state == before.state);
    FUZZ_CHECK(after.mode == before.mode);
    FUZZ_CHECK(after.values == before.values);
    FUZZ_CHECK(after.node_id == before.node_id);
    FUZZ_CHECK(after.flash == before.flash);
  }

  // The state machine sequence.
  using Code = protocol::StateCommandCode;
  const auto command = state_command_of(frame);
  const auto by = [&](Code code) { return accepted && for_us && command && *command == code; };
  if (after.state != before.state) {
    if (after.state == DriveState::operation_enabled) {
      FUZZ_CHECK(before.state == DriveState::switched_on && by(Code::enable_operation));
    }
    if (after.state == DriveState::switched_on) {
      FUZZ_CHECK((before.state == DriveState::ready_to_switch_on && by(Code::switch_on)) ||
                 (before.state == DriveState::operation_enabled && by(Code::disable_operation)));
    }
    if (after.state == DriveState::ready_to_switch_on) {
      FUZZ_CHECK(by(Code::shutdown));
    }
  }

  // Parameters: nothing changes while the power stage is on or a flash write
  // is pending; only in-range, consistent writes change a value, and only
  // their own.
  if ((frame.id & 0x7F0U) == protocol::ParameterRequest::kBaseId && for_us) {
    protocol::ParameterRequest request;
    if (protocol::decode(frame, request) == protocol::DecodeStatus::ok) {
      const auto operation = static_cast<protocol::ParameterOperation>(request.operation);
      if (power_stage_state(before.state)) {
        FUZZ_CHECK(after.values == before.values);
        FUZZ_CHECK(after.flash == before.flash);
      } else if (operation == protocol::ParameterOperation::write) {
        auto expected = before.values;
        if (!before.storing && firmware::Parameters::check(request.index, request.value_milli) ==
                                   protocol::ParameterStatus::ok) {
          expected[request.index] = request.value_milli;
          if (!firmware::Parameters::consistent(expected)) {
            expected = before.values;
          }
        }
        FUZZ_CHECK(after.values == expected);
      }
      if (operation != protocol::ParameterOperation::save) {
        FUZZ_CHECK(after.flash == before.flash);
      }
    }
  } else if (for_us) {
    FUZZ_CHECK(after.values == before.values);
    FUZZ_CHECK(after.flash == before.flash);
  }
}

// Outputs are written by the tick: after_tick says one just ran (a state
// change by a frame reaches the PWM at the next tick, within one period).
void check_outputs(const Application& app, kiwi::fakes::FakeBoard& fake, bool after_tick) {
  if (after_tick && !power_stage_state(app.state())) {
    for (const float duty : fake.pwm.duty()) {
      FUZZ_CHECK(duty == 0.0F);
    }
  }
  for (const auto& frame : fake.can.sent()) {
    check_sent(frame);
  }
  fake.can.sent().clear();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ByteReader input(data, size);
  const bool over_hil_board = (input.byte() & 1U) != 0U;
  kiwi::fakes::FakeBoard fake;
  kiwi::fakes::FakeController controller;
  const auto config = config_for();
  // Sensors on the fake board's pins, or a HIL board over its CAN bus.
  std::optional<kiwi::board::HilBoard> hil;
  if (over_hil_board) {
    hil.emplace(fake.can);
  }
  const kiwi::hal::Board board = hil ? kiwi::hal::Board{*hil, *hil,          *hil,       *hil, fake.clock,
                                                        *hil, fake.watchdog, fake.flash, *hil, fake.console}
                                     : fake.board();
  Application app(board, controller, config, hil ? &*hil : nullptr);
  app.begin();
  if (hil) {
    hil->start(config.tick_period_us, app);
  }
  check_outputs(app, fake, true);

  while (!input.empty()) {
    const std::uint8_t kind = input.byte();
    if (kind % 4 == 3) {  // ticks with new sensor readings
      const int ticks = 1 + input.byte() % 16;
      const std::array<int, 3> delta{static_cast<std::int8_t>(input.byte()),
                                     static_cast<std::int8_t>(input.byte()),
                                     static_cast<std::int8_t>(input.byte())};
      fake.analog.sample().bus_voltage_v = static_cast<float>(input.byte()) * 0.25F;
      const DriveState before = app.state();
      for (int i = 0; i < ticks; ++i) {
        fake.encoders.advance(delta);
        fake.clock.advance_us(config.tick_period_us);
        if (hil) {
          hil->on_tick();
        } else {
          app.on_tick();
        }
        app.poll_can();
        app.run_background();
      }
      const DriveState after = app.state();
      if (after != before) {
        FUZZ_CHECK(after != DriveState::operation_enabled && after != DriveState::switched_on &&
                   after != DriveState::ready_to_switch_on);
      }
      check_outputs(app, fake, true);
      continue;
    }

    kiwi::hal::CanFrame frame{};
    if (kind % 4 == 0) {  // any frame
      frame.id = static_cast<std::uint16_t>(input.value<std::uint16_t>() & 0x7FFU);
      frame.length = static_cast<std::uint8_t>(input.byte() % 9);
      for (auto& byte : frame.data) {
        byte = input.byte();
      }
    } else if (kind % 4 == 1) {  // a well-formed message, mostly for this drive
      const std::uint8_t node =
          input.byte() < 224 ? app.node_id() : static_cast<std::uint8_t>(input.byte() % 16);
      encode_message_at(input.byte() % std::tuple_size_v<protocol::AllMessages>, input, node, frame,
                        std::make_index_sequence<std::tuple_size_v<protocol::AllMessages>>{});
    } else {  // a state command for this drive
      protocol::StateCommand command;
      command.command = static_cast<std::uint8_t>(1 + input.byte() % 7);
      command.mode = static_cast<std::uint8_t>(input.byte() % 3);
      protocol::encode(command, app.node_id(), frame);
    }
    const Snapshot before = snapshot(app, fake);
    fake.can.deliver(frame);
    app.poll_can();
    const Snapshot after = snapshot(app, fake);
    check_frame_effects(before, after, frame);
    check_outputs(app, fake, false);
  }
  return 0;
}
