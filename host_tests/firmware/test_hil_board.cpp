// The HIL board (boards/hil): sensor samples in over CAN, one tick per
// sample, actuator frames out with the sample's sequence, retransmits
// answered again, lost and split samples counted; alone against a fake bus,
// and with the application on it.
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "app_test_support.hpp"
#include "kiwi/board/hil_board.hpp"

using kiwi::board::HilBoard;
using kiwi::fakes::FakeCan;
using kiwi::hal::BridgeMode;
using kiwi::test::AppHarness;
using kiwi::test::check_outputs_off;
using kiwi::test::DriveState;
using kiwi::test::ParameterIndex;
using kiwi::test::Vector3f;
namespace protocol = kiwi::protocol;
namespace fault = kiwi::protocol::fault;
using Operation = kiwi::protocol::ParameterOperation;
using namespace kiwi::test::ticks;

namespace {

// Stands in for the application: on each tick it records what the board's
// sensors read and writes the duties it was given.
class RecordingTick final : public kiwi::hal::TickHandler {
 public:
  explicit RecordingTick(HilBoard& board) : board_(board) {}
  void on_tick() override {
    ++ticks;
    with_sample += board_.sample_ready() ? 1 : 0;
    counts = board_.counts();
    bus_voltage_v = board_.latest().bus_voltage_v;
    board_.set_duties(duty);
    board_.set_mode(mode);
  }
  int ticks = 0;
  int with_sample = 0;
  std::array<std::uint16_t, 3> counts{};
  float bus_voltage_v = 0.0F;
  std::array<float, 3> duty{0.5F, 0.0F, -0.25F};
  BridgeMode mode = BridgeMode::drive;

 private:
  HilBoard& board_;
};

}  // namespace

TEST_GROUP(HilBoard) {
  FakeCan bus;
  HilBoard board{bus};
  RecordingTick drive{board};

  void setup() override {
    board.start(1000, drive);
  }

  template <typename Message>
  void deliver(const Message& message, std::uint8_t node_id = 1) {
    kiwi::hal::CanFrame frame;
    protocol::encode(message, node_id, frame);
    bus.deliver(frame);
  }

  void sample(std::uint8_t sequence, std::uint16_t count_1 = 0) {
    protocol::HilSensorEncoders encoders;
    encoders.encoder_count_1 = count_1;
    encoders.sequence = sequence;
    encoders.currents_valid = true;
    protocol::HilSensorAnalog analog;
    analog.bus_voltage_v = 24.0F;
    analog.sequence = sequence;
    deliver(encoders);
    deliver(analog);
    drain();
  }

  // What the drive's poll would see: every frame not taken by the board.
  std::vector<kiwi::hal::CanFrame> drain() {
    std::vector<kiwi::hal::CanFrame> passed;
    kiwi::hal::CanFrame frame;
    while (board.receive(frame)) {
      passed.push_back(frame);
    }
    return passed;
  }

  std::size_t answers() {
    std::size_t n = 0;
    for (const auto& frame : bus.sent()) {
      n += frame.id == protocol::HilActuator::kBaseId + 1 ? 1U : 0U;
    }
    return n;
  }

  protocol::HilActuator last_answer() {
    protocol::HilActuator actuator{};
    CHECK_TRUE(!bus.sent().empty());
    CHECK_TRUE(protocol::decode(bus.sent().back(), actuator) == protocol::DecodeStatus::ok);
    return actuator;
  }
};

TEST(HilBoard, ACompleteSampleIsOneTickAnsweredWithItsSequenceAndDuties) {
  sample(5, 1234);
  CHECK_TRUE(board.sample_pending());
  LONGS_EQUAL(0, answers());
  board.on_tick();
  LONGS_EQUAL(1, drive.with_sample);
  LONGS_EQUAL(1234, drive.counts[0]);
  DOUBLES_EQUAL(24.0, drive.bus_voltage_v, 0.25);
  CHECK_FALSE(board.sample_pending());
  const auto actuator = last_answer();
  LONGS_EQUAL(5, actuator.sequence);
  DOUBLES_EQUAL(0.5, actuator.duty_1, 1e-3);
  DOUBLES_EQUAL(-0.25, actuator.duty_3, 1e-3);
  LONGS_EQUAL(static_cast<int>(protocol::BridgeModeCode::drive), actuator.bridge_mode);
  LONGS_EQUAL(0, board.counters().sequence_errors);
  LONGS_EQUAL(2, board.counters().received_frames);
  LONGS_EQUAL(1, board.counters().sent_frames);
}

TEST(HilBoard, ATickWithoutASampleRunsTheDriveButAnswersNothing) {
  board.on_tick();
  LONGS_EQUAL(1, drive.ticks);
  LONGS_EQUAL(0, drive.with_sample);
  LONGS_EQUAL(0, answers());
}

TEST(HilBoard, HalvesOfDifferentSamplesAreCounted) {
  protocol::HilSensorAnalog analog;
  analog.sequence = 7;
  deliver(analog);
  protocol::HilSensorEncoders encoders;
  encoders.sequence = 8;
  deliver(encoders);
  drain();
  CHECK_FALSE(board.sample_pending());
  LONGS_EQUAL(1, board.counters().sequence_errors);
}

TEST(HilBoard, ARetransmittedSampleIsAnsweredAgainWithoutATick) {
  sample(3);
  board.on_tick();
  sample(3);  // the plant missed the answer
  CHECK_FALSE(board.sample_pending());
  LONGS_EQUAL(1, drive.ticks);
  LONGS_EQUAL(2, answers());
  LONGS_EQUAL(3, last_answer().sequence);
  LONGS_EQUAL(0, board.counters().sequence_errors);
}

TEST(HilBoard, ABridgeStopBetweenSamplesChangesTheRetransmittedAnswer) {
  sample(3);
  board.on_tick();
  board.set_duties({});  // an immediate stop while samples are missing
  board.set_mode(BridgeMode::coast);
  sample(3);
  const auto again = last_answer();
  LONGS_EQUAL(3, again.sequence);
  DOUBLES_EQUAL(0.0, again.duty_1, 0.0);
  LONGS_EQUAL(static_cast<int>(protocol::BridgeModeCode::coast), again.bridge_mode);
}

TEST(HilBoard, LostAndUntickedSamplesAreCounted) {
  sample(0);
  board.on_tick();
  sample(1);
  board.on_tick();
  sample(5);  // 2..4 lost
  LONGS_EQUAL(1, board.counters().sequence_errors);
  board.on_tick();
  sample(6);
  sample(7);  // 6 was never ticked
  LONGS_EQUAL(2, board.counters().sequence_errors);
}

TEST(HilBoard, OtherFramesPassThroughToTheDrive) {
  protocol::TwistCommand twist;
  deliver(twist);
  protocol::HilSensorEncoders other_node;
  deliver(other_node, 2);
  kiwi::hal::CanFrame short_frame;  // malformed: the drive counts it
  short_frame.id = static_cast<std::uint16_t>(protocol::HilSensorAnalog::kBaseId + 1);
  short_frame.length = 2;
  bus.deliver(short_frame);
  LONGS_EQUAL(3, drain().size());
  LONGS_EQUAL(0, board.counters().received_frames);
}

TEST(HilBoard, TheNodeIdFollowsTheDrive) {
  board.address(4);
  protocol::HilSensorEncoders encoders;
  deliver(encoders, 4);
  protocol::HilSensorAnalog analog;
  deliver(analog, 4);
  CHECK_TRUE(drain().empty());
  board.on_tick();
  LONGS_EQUAL(protocol::HilActuator::kBaseId + 4, bus.sent().back().id);
}

TEST(HilBoard, AnAnswerTheBusCannotQueueIsCounted) {
  sample(0);
  bus.refuse_sends(true);
  board.on_tick();
  LONGS_EQUAL(1, board.counters().dropped_frames);
}

// ---------------------------------------------------------------- with the application

TEST_GROUP(HilBoardWithTheApplication) {
  AppHarness<> h{kiwi::test::test_config(), kiwi::test::Sensors::over_hil_board};
  std::uint8_t sequence = 0;
  std::array<std::uint16_t, 3> counts{};

  void sensors(std::uint8_t seq, float bus_v = 24.0F) {
    protocol::HilSensorEncoders encoders;
    encoders.encoder_count_1 = counts[0];
    encoders.encoder_count_2 = counts[1];
    encoders.encoder_count_3 = counts[2];
    encoders.sequence = seq;
    encoders.currents_valid = true;
    protocol::HilSensorAnalog analog;
    analog.motor_current_1_a = 0.5F;
    analog.bus_voltage_v = bus_v;
    analog.sequence = seq;
    h.deliver(analog);
    h.deliver(encoders);
    h.app().poll_can();
  }

  // One lock-step exchange: sensors in, a tick, the actuator frame out.
  protocol::HilActuator exchange() {
    sensors(sequence);
    CHECK_TRUE(h.hil().sample_pending());
    h.hil().on_tick();
    protocol::HilActuator actuator{};
    CHECK_TRUE(h.last_sent(actuator));
    ++sequence;
    return actuator;
  }
};

TEST(HilBoardWithTheApplication, EachSensorSampleGivesOneActuatorFrameWithItsSequence) {
  h.controller.voltage_offset_v = Vector3f(6.0F, 0.0F, -3.0F);
  h.controller.volts_per_twist = 0.0F;
  h.enable();
  for (int i = 0; i < 300; ++i) {
    const auto actuator = exchange();
    LONGS_EQUAL(static_cast<std::uint8_t>(sequence - 1), actuator.sequence);
    if (i % 20 == 0) {
      h.twist(0.1F, 0.0F, 0.0F);
    }
  }
  LONGS_EQUAL(300, h.count_sent<protocol::HilActuator>());
  protocol::HilActuator actuator{};
  h.last_sent(actuator);
  DOUBLES_EQUAL(0.25, actuator.duty_1, 1e-4);
  DOUBLES_EQUAL(-0.125, actuator.duty_3, 1e-4);
  LONGS_EQUAL(static_cast<int>(protocol::BridgeModeCode::drive), actuator.bridge_mode);
  LONGS_EQUAL(0, h.app().bad_input().total());
  // The board's own PWM is not part of a HIL board.
  check_outputs_off(h, BridgeMode::coast);
}

TEST(HilBoardWithTheApplication, TheControllerSeesTheSensorFrames) {
  h.enable();
  exchange();
  counts = {200, 0, 65436};
  exchange();
  const float rad_per_count =
      6.2831853F / static_cast<float>(kiwi::test::test_config().encoder_counts_per_wheel_rev);
  DOUBLES_EQUAL(200 * rad_per_count, h.controller.last_input.wheel_angle_increment_rad(0), 1e-6);
  DOUBLES_EQUAL(-100 * rad_per_count, h.controller.last_input.wheel_angle_increment_rad(2), 1e-6);
  DOUBLES_EQUAL(0.5, h.controller.last_input.motor_current_a(0), 1e-6);
  CHECK_TRUE(h.controller.last_input.currents_valid);
}

TEST(HilBoardWithTheApplication, ATickWithoutASampleDoesNothing) {
  h.enable();
  exchange();
  const int steps = h.controller.steps;
  const auto sent = h.count_sent<protocol::HilActuator>();
  h.hil().on_tick();
  LONGS_EQUAL(steps, h.controller.steps);
  LONGS_EQUAL(sent, h.count_sent<protocol::HilActuator>());
}

TEST(HilBoardWithTheApplication, MissingSamplesWhileEnabledLatchAFault) {
  h.parameter(Operation::write, ParameterIndex::command_timeout_ms, 1000000);
  h.enable();
  exchange();
  for (int i = 0; i < kTicksPerSecond - 1; ++i) {
    h.hil().on_tick();
  }
  LONGS_EQUAL(0, h.app().faults());
  h.hil().on_tick();
  LONGS_EQUAL(fault::hil_sensor_lost, h.app().faults());
  const auto actuator = exchange();  // the next sample gets bridges off
  LONGS_EQUAL(static_cast<int>(protocol::BridgeModeCode::coast), actuator.bridge_mode);
  DOUBLES_EQUAL(0.0, actuator.duty_1, 0.0);
}

TEST(HilBoardWithTheApplication, LostSamplesEndInTheFaultStateAndARetransmitGetsTheBridgesOff) {
  h.controller.voltage_offset_v = Vector3f(6.0F, 0.0F, -3.0F);
  h.enable();
  exchange();
  const auto driven = exchange();
  LONGS_EQUAL(static_cast<int>(protocol::BridgeModeCode::drive), driven.bridge_mode);
  for (int i = 0; i < kCommandTimeoutTicks; ++i) {  // ticks without a sample (the plant is gone)
    h.hil().on_tick();
  }
  LONGS_EQUAL(fault::hil_sensor_lost, h.app().faults());
  // The immediate reaction completes without waiting for a sample.
  CHECK(h.app().state() == DriveState::fault);
  // The plant comes back and retransmits the sample it had no answer to: the
  // answer repeats its sequence but no longer the duties of before the fault.
  --sequence;
  sensors(sequence);
  CHECK_FALSE(h.hil().sample_pending());
  protocol::HilActuator again{};
  CHECK_TRUE(h.last_sent(again));
  LONGS_EQUAL(driven.sequence, again.sequence);
  LONGS_EQUAL(static_cast<int>(protocol::BridgeModeCode::coast), again.bridge_mode);
  DOUBLES_EQUAL(0.0, again.duty_1, 0.0);
  DOUBLES_EQUAL(0.0, again.duty_3, 0.0);
}

TEST(HilBoardWithTheApplication, HalvesOfDifferentSamplesAreCounted) {
  protocol::HilSensorAnalog analog;
  analog.sequence = 7;
  h.deliver(analog);
  protocol::HilSensorEncoders encoders;
  encoders.sequence = 8;
  h.deliver(encoders);
  h.app().poll_can();
  CHECK_FALSE(h.hil().sample_pending());
  LONGS_EQUAL(1, h.app().bad_input().hil_sequence_error);
}

TEST(HilBoardWithTheApplication, LostAndRepeatedExchangesAreCounted) {
  exchange();    // 0
  exchange();    // 1
  sequence = 5;  // 2..4 lost
  exchange();    // 5
  LONGS_EQUAL(1, h.app().bad_input().hil_sequence_error);
  sensors(6);
  sensors(7);  // 6 was never ticked: lost
  LONGS_EQUAL(2, h.app().bad_input().hil_sequence_error);
}

TEST(HilBoardWithTheApplication, ARetransmittedSampleIsAnsweredAgainWithoutATick) {
  h.enable();
  exchange();
  const auto first = exchange();
  const int steps = h.controller.steps;
  const auto answers = h.count_sent<protocol::HilActuator>();
  --sequence;
  sensors(sequence);  // the plant missed our answer and sends the same sample again
  CHECK_FALSE(h.hil().sample_pending());
  LONGS_EQUAL(answers + 1, h.count_sent<protocol::HilActuator>());
  protocol::HilActuator again{};
  CHECK_TRUE(h.last_sent(again));
  LONGS_EQUAL(first.sequence, again.sequence);
  DOUBLES_EQUAL(first.duty_1, again.duty_1, 0.0);
  LONGS_EQUAL(steps, h.controller.steps);
  LONGS_EQUAL(0, h.app().bad_input().hil_sequence_error);
  ++sequence;
  exchange();  // and the exchange goes on
  LONGS_EQUAL(0, h.app().bad_input().hil_sequence_error);
}

TEST(HilBoardWithTheApplication, HilSensorsFeedTheSafetyChecks) {
  h.enable();
  exchange();
  for (int i = 0; i < 10; ++i) {
    sensors(sequence++, 5.0F);
    h.hil().on_tick();
  }
  LONGS_EQUAL(fault::bus_under_voltage, h.app().faults());
}
