// The CAN codec: layouts, scaling, rounding, saturation and rejection. The
// DBC agreement is checked separately (protocol.dbc_cross_check).
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <tuple>
#include <type_traits>

#include "kiwi/protocol/frames.hpp"
#include "kiwi/protocol/parameter_table.hpp"

// CppUTest last: it redefines new.
#include "CppUTest/TestHarness.h"

namespace protocol = kiwi::protocol;
using kiwi::hal::CanFrame;

namespace {

template <typename Message>
CanFrame encoded(const Message& message, std::uint8_t node_id = 1) {
  CanFrame frame;
  CHECK_TRUE(protocol::encode(message, node_id, frame));
  return frame;
}

template <typename Message>
Message decoded(const CanFrame& frame) {
  Message message{};
  CHECK(protocol::decode(frame, message) == protocol::DecodeStatus::ok);
  return message;
}

// The encoder's rounding, specified in float arithmetic: lround((value -
// offset) / factor), saturated below raw_min - 0.5 and above raw_max + 0.5.
// The codec computes it in integers; every result must be this one.
bool float_physical_to_raw(const protocol::SignalSpec& spec, float value, std::int64_t& raw) {
  if (!std::isfinite(value)) {
    raw = spec.raw_min > 0 ? spec.raw_min : (spec.raw_max < 0 ? spec.raw_max : 0);
    return false;
  }
  const float steps = (value - spec.offset) / spec.factor;
  if (steps < static_cast<float>(spec.raw_min) - 0.5F) {
    raw = spec.raw_min;
    return false;
  }
  if (steps > static_cast<float>(spec.raw_max) + 0.5F) {
    raw = spec.raw_max;
    return false;
  }
  raw = std::lround(steps);
  raw = raw < spec.raw_min ? spec.raw_min : (raw > spec.raw_max ? spec.raw_max : raw);
  return true;
}

// Compares one value; keeps the first disagreement's description.
struct RoundingCheck {
  long compared = 0;
  long disagreements = 0;
  SimpleString first;

  void operator()(const protocol::SignalSpec& spec, float value) {
    std::int64_t expected = 0;
    std::int64_t raw = 0;
    const bool expected_exact = float_physical_to_raw(spec, value, expected);
    const bool exact = protocol::physical_to_raw(spec, value, raw);
    ++compared;
    if (raw == expected && exact == expected_exact) {
      return;
    }
    if (disagreements++ == 0) {
      first = StringFromFormat("%s: %.9g (0x%08x) encodes as %lld (%s), the float rounding gives %lld (%s)",
                               spec.name, static_cast<double>(value), std::bit_cast<std::uint32_t>(value),
                               static_cast<long long>(raw), exact ? "exact" : "saturated",
                               static_cast<long long>(expected), expected_exact ? "exact" : "saturated");
    }
  }
};

// The floats within 32 steps of the float nearest to x.
void check_around(RoundingCheck& check_rounding, const protocol::SignalSpec& spec, double x) {
  float below = static_cast<float>(x);
  float above = below;
  check_rounding(spec, below);
  for (int step = 0; step < 32; ++step) {
    below = std::nextafter(below, -std::numeric_limits<float>::infinity());
    above = std::nextafter(above, std::numeric_limits<float>::infinity());
    check_rounding(spec, below);
    check_rounding(spec, above);
  }
}

template <typename Visitor>
void for_each_float_signal(Visitor&& visit) {
  std::apply(
      [&](auto... prototypes) {
        const auto signals = [&](auto prototype) {
          for_each_signal(prototype, [&](const protocol::SignalSpec& spec, auto& field) {
            if constexpr (std::is_same_v<std::remove_reference_t<decltype(field)>, float>) {
              visit(spec);
            }
          });
        };
        (signals(prototypes), ...);
      },
      protocol::AllMessages{});
}

}  // namespace

TEST_GROUP(CodecRounding){};

// Every step's rounding boundary (k + 0.5) * factor is where an inexact
// method would round the other way: the floats next to it, at both range
// ends, around zero and at 512 raw values across each signal's range.
TEST(CodecRounding, MatchesTheFloatDivisionNextToEveryKindOfBoundary) {
  RoundingCheck check;
  for_each_float_signal([&](const protocol::SignalSpec& spec) {
    const auto around_raw = [&](std::int64_t k) {
      for (const double half : {-0.5, 0.0, 0.5}) {
        check_around(check, spec,
                     (static_cast<double>(k) + half) * static_cast<double>(spec.factor) +
                         static_cast<double>(spec.offset));
      }
    };
    for (std::int64_t k = -3; k <= 3; ++k) {
      around_raw(spec.raw_min + k);
      around_raw(k);
      around_raw(spec.raw_max + k);
    }
    const double span = static_cast<double>(spec.raw_max) - static_cast<double>(spec.raw_min);
    for (int sample = 1; sample < 512; ++sample) {
      around_raw(spec.raw_min + static_cast<std::int64_t>(span * sample / 512.0));
    }
  });
  CHECK(check.compared > 1000000);
  LONGS_EQUAL_TEXT(0, check.disagreements, check.first.asCharString());
}

// Floats of every exponent, sign and payload (NaN, infinities, subnormals
// included), from a fixed pseudo-random sequence.
TEST(CodecRounding, MatchesTheFloatDivisionForArbitraryBitPatterns) {
  RoundingCheck check;
  for_each_float_signal([&](const protocol::SignalSpec& spec) {
    std::uint32_t state = 0x2545F491U;
    for (int sample = 0; sample < 100000; ++sample) {
      state ^= state << 13U;
      state ^= state >> 17U;
      state ^= state << 5U;
      check(spec, std::bit_cast<float>(state));
    }
    for (std::uint32_t subnormal = 1U; subnormal < 0x00800000U; subnormal = subnormal * 3U + 1U) {
      check(spec, std::bit_cast<float>(subnormal));
      check(spec, std::bit_cast<float>(subnormal | 0x80000000U));
    }
  });
  CHECK(check.compared > 1000000);
  LONGS_EQUAL_TEXT(0, check.disagreements, check.first.asCharString());
}

TEST_GROUP(Codec){};

TEST(Codec, TwistCommandIsLittleEndianSignedMilliUnits) {
  protocol::TwistCommand twist;
  twist.xi_dot_m_s = 1.0F;
  twist.eta_dot_m_s = -0.5F;
  twist.omega_rad_s = 0.001F;
  twist.alive_counter = 200;
  const CanFrame frame = encoded(twist, 3);
  LONGS_EQUAL(0x033, frame.id);
  LONGS_EQUAL(7, frame.length);
  BYTES_EQUAL(0xE8, frame.data[0]);  // 1000 = 0x03E8
  BYTES_EQUAL(0x03, frame.data[1]);
  BYTES_EQUAL(0x0C, frame.data[2]);  // -500 = 0xFE0C
  BYTES_EQUAL(0xFE, frame.data[3]);
  BYTES_EQUAL(0x01, frame.data[4]);
  BYTES_EQUAL(0x00, frame.data[5]);
  BYTES_EQUAL(200, frame.data[6]);
}

TEST(Codec, RoundTripKeepsValuesToHalfAStep) {
  protocol::OdometryPose pose;
  pose.x_m = -1234.5678F;
  pose.y_m = 8000.0004F;
  pose.heading_rad = -3.14159F;
  const auto back = decoded<protocol::OdometryPose>(encoded(pose));
  DOUBLES_EQUAL(-1234.568, back.x_m, 0.0005 + 1e-3);
  DOUBLES_EQUAL(8000.000, back.y_m, 0.0005 + 1e-3);
  DOUBLES_EQUAL(-3.1416, back.heading_rad, 0.00005 + 1e-6);
}

TEST(Codec, TwentyFourBitSignalsSignExtend) {
  protocol::OdometryPose pose;
  pose.x_m = -0.001F;
  const CanFrame frame = encoded(pose);
  BYTES_EQUAL(0xFF, frame.data[0]);
  BYTES_EQUAL(0xFF, frame.data[1]);
  BYTES_EQUAL(0xFF, frame.data[2]);
  BYTES_EQUAL(0x00, frame.data[3]);  // y starts here
  DOUBLES_EQUAL(-0.001, decoded<protocol::OdometryPose>(frame).x_m, 1e-7);
}

TEST(Codec, SingleBitFlagsLandOnTheirBits) {
  protocol::Heartbeat heartbeat;
  heartbeat.state = 4;
  heartbeat.fault_bits = protocol::fault::command_timeout | protocol::fault::emergency_stop;
  heartbeat.hil_mode = true;
  heartbeat.motion_command_seen = true;
  heartbeat.bad_input_total = 0xBEEF;
  const CanFrame frame = encoded(heartbeat);
  BYTES_EQUAL(4, frame.data[0]);
  BYTES_EQUAL(0x01, frame.data[2]);
  BYTES_EQUAL(0x02, frame.data[3]);
  BYTES_EQUAL((1U << 2U) | (1U << 4U), frame.data[5]);
  BYTES_EQUAL(0xEF, frame.data[6]);
  BYTES_EQUAL(0xBE, frame.data[7]);
  const auto back = decoded<protocol::Heartbeat>(frame);
  CHECK_TRUE(back.hil_mode);
  CHECK_TRUE(back.motion_command_seen);
  CHECK_FALSE(back.voltage_saturated);
}

TEST(Codec, EncodeSaturatesAndReportsIt) {
  protocol::TwistCommand twist;
  twist.xi_dot_m_s = 50.0F;  // the DBC range is +-10 m/s
  CanFrame frame;
  CHECK_FALSE(protocol::encode(twist, 1, frame));
  DOUBLES_EQUAL(10.0, decoded<protocol::TwistCommand>(frame).xi_dot_m_s, 1e-6);
}

TEST(Codec, NonFiniteValuesEncodeAsZeroAndAreReported) {
  protocol::WheelSpeeds speeds;
  speeds.wheel_speed_1_rad_s = std::numeric_limits<float>::quiet_NaN();
  speeds.wheel_speed_2_rad_s = std::numeric_limits<float>::infinity();
  CanFrame frame;
  CHECK_FALSE(protocol::encode(speeds, 1, frame));
  const auto back = decoded<protocol::WheelSpeeds>(frame);
  DOUBLES_EQUAL(0.0, back.wheel_speed_1_rad_s, 0.0);
  DOUBLES_EQUAL(0.0, back.wheel_speed_2_rad_s, 0.0);
}

TEST(Codec, WrongLengthIsRejected) {
  CanFrame frame = encoded(protocol::TwistCommand{});
  frame.length = 8;
  protocol::TwistCommand twist;
  CHECK(protocol::decode(frame, twist) == protocol::DecodeStatus::wrong_length);
  frame.length = 6;
  CHECK(protocol::decode(frame, twist) == protocol::DecodeStatus::wrong_length);
}

TEST(Codec, RawValuesOutsideTheDbcRangeAreRejected) {
  CanFrame frame = encoded(protocol::TwistCommand{});
  frame.data[0] = 0x11;  // 10001 = 10.001 m/s, one step above the range
  frame.data[1] = 0x27;
  protocol::TwistCommand twist;
  CHECK(protocol::decode(frame, twist) == protocol::DecodeStatus::out_of_range);

  protocol::StateCommand command_frame;
  command_frame.command = 1;
  CanFrame state = encoded(command_frame);
  state.data[0] = 0;  // command codes start at 1
  CHECK(protocol::decode(state, command_frame) == protocol::DecodeStatus::out_of_range);
  state.data[0] = 8;
  CHECK(protocol::decode(state, command_frame) == protocol::DecodeStatus::out_of_range);
}

TEST(Codec, IdentifierIsBasePlusNodeId) {
  for (std::uint8_t node = protocol::kNodeIdMin; node <= protocol::kNodeIdMax; ++node) {
    const CanFrame frame = encoded(protocol::Heartbeat{}, node);
    LONGS_EQUAL(protocol::Heartbeat::kBaseId + node, frame.id);
    LONGS_EQUAL(node, protocol::node_id_of(frame.id));
    protocol::MessageKind kind{};
    CHECK_TRUE(protocol::kind_from_id(frame.id, kind));
    CHECK(kind == protocol::MessageKind::heartbeat);
  }
}

TEST(Codec, UnusedIdentifierBlocksAreUnknown) {
  protocol::MessageKind kind{};
  CHECK_FALSE(protocol::kind_from_id(0x000, kind));  // CANopen NMT
  CHECK_FALSE(protocol::kind_from_id(0x081, kind));  // CANopen EMCY of node 1
  CHECK_FALSE(protocol::kind_from_id(0x181, kind));  // CANopen TPDO1 of node 1
  CHECK_FALSE(protocol::kind_from_id(0x601, kind));  // CANopen SDO request
  CHECK_FALSE(protocol::kind_from_id(0x701, kind));  // CANopen heartbeat
}

// Every identifier block lies in a CiA 301 restricted range, so no CANopen
// device transmits on it (docs/protocol.md, "Coexistence with CANopen"),
// except the gain upload's, which the restricted ranges have no room left
// for: they lie in 0x680-0x6DF, which the predefined connection set leaves
// unassigned, and run only while a drive is being retuned.
TEST(Codec, EveryMessageLivesInCanOpenRestrictedIdentifiers) {
  const auto restricted = [](unsigned id) {
    return (id >= 0x001 && id <= 0x07F) || (id >= 0x101 && id <= 0x180) || (id >= 0x6E0 && id <= 0x6FF) ||
           (id >= 0x780 && id <= 0x7DF);
  };
  const auto unassigned = [](unsigned id) { return id >= 0x680 && id <= 0x6DF; };
  const auto check = [&](auto prototype) {
    using Message = decltype(prototype);
    const bool gain_upload = Message::kKind == protocol::MessageKind::gain_upload_request ||
                             Message::kKind == protocol::MessageKind::gain_upload_data ||
                             Message::kKind == protocol::MessageKind::gain_upload_status ||
                             Message::kKind == protocol::MessageKind::gain_set_in_use;
    const auto fits = [&](unsigned id) { return gain_upload ? unassigned(id) : restricted(id); };
    CHECK_TEXT(fits(Message::kBaseId + protocol::kNodeIdMin), Message::kName);
    CHECK_TEXT(fits(Message::kBaseId + protocol::kNodeIdMax), Message::kName);
  };
  std::apply([&](auto... prototypes) { (check(prototypes), ...); }, protocol::AllMessages{});
}

TEST(Codec, EveryMessageRoundTripsAtItsRangeEnds) {
  std::apply(
      [](auto... prototypes) {
        const auto check = [](auto prototype, bool low) {
          using Message = decltype(prototype);
          Message message{};
          for_each_signal(message, [&](const protocol::SignalSpec& spec, auto& field) {
            using Field = std::remove_reference_t<decltype(field)>;
            const std::int64_t raw = low ? spec.raw_min : spec.raw_max;
            if constexpr (std::is_same_v<Field, float>) {
              field = protocol::raw_to_physical(spec, raw);
            } else if constexpr (std::is_same_v<Field, bool>) {
              field = raw != 0;
            } else {
              field = static_cast<Field>(raw);
            }
          });
          CanFrame frame;
          CHECK_TEXT(protocol::encode(message, 2, frame), Message::kName);
          Message back{};
          CHECK_TEXT(protocol::decode(frame, back) == protocol::DecodeStatus::ok, Message::kName);
          CanFrame again;
          protocol::encode(back, 2, again);
          MEMCMP_EQUAL(frame.data.data(), again.data.data(), frame.data.size());
        };
        (check(prototypes, true), ...);
        (check(prototypes, false), ...);
      },
      protocol::AllMessages{});
}

TEST(Codec, ParameterTableDefaultsLieInTheirRanges) {
  for (const auto& spec : protocol::kParameterSpecs) {
    CHECK_TEXT(spec.min_milli <= spec.default_milli && spec.default_milli <= spec.max_milli, spec.name);
    if (spec.integer) {
      LONGS_EQUAL_TEXT(0, spec.default_milli % 1000, spec.name);
    }
  }
}
