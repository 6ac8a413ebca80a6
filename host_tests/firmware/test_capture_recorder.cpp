// The drive-side capture buffer: what a sample holds at the control rate and
// decimated, where recording ends, and what the tick hands it.
#include <array>
#include <cstdint>

#include "app_test_support.hpp"

using kiwi::firmware::CaptureRecorder;
using kiwi::firmware::CaptureSample;
using kiwi::test::AppHarness;
using kiwi::test::ParameterIndex;
using kiwi::test::Vector3f;
using State = CaptureRecorder::State;
using Operation = kiwi::protocol::ParameterOperation;

TEST_GROUP(CaptureRecorder) {
  std::array<CaptureSample, 4> storage{};
  CaptureRecorder recorder{storage};

  void tick(std::int16_t increment, float current_a, float voltage_v) {
    recorder.record({increment, 0, 0}, Vector3f(current_a, 0.0F, 0.0F), Vector3f(voltage_v, 0.0F, 0.0F));
  }
};

TEST(CaptureRecorder, RecordsNothingUntilStarted) {
  tick(5, 1.0F, 2.0F);
  CHECK(recorder.state() == State::idle);
  LONGS_EQUAL(0, recorder.count());
  LONGS_EQUAL(0, recorder.id());
}

TEST(CaptureRecorder, AtTheControlRateEachTickIsASampleInThousandths) {
  CHECK_TRUE(recorder.start(1));
  recorder.record({3, -4, 0}, Vector3f(1.234F, -0.5F, 0.0F), Vector3f(12.0F, -6.5F, 0.001F));
  LONGS_EQUAL(1, recorder.count());
  const CaptureSample& s = recorder.sample(0);
  LONGS_EQUAL(12000, s.voltage_mv[0]);
  LONGS_EQUAL(-6500, s.voltage_mv[1]);
  LONGS_EQUAL(1, s.voltage_mv[2]);
  LONGS_EQUAL(1234, s.current_ma[0]);
  LONGS_EQUAL(-500, s.current_ma[1]);
  LONGS_EQUAL(3, s.encoder_increment[0]);
  LONGS_EQUAL(-4, s.encoder_increment[1]);
}

TEST(CaptureRecorder, ADecimatedSampleAveragesTheCurrentAndSumsTheIncrements) {
  CHECK_TRUE(recorder.start(2));
  tick(1, 0.1F, 1.0F);  // the first sample at once
  tick(2, 1.0F, 2.0F);
  tick(3, 2.0F, 3.0F);  // the second: the two ticks since, the voltage of this tick
  LONGS_EQUAL(2, recorder.count());
  LONGS_EQUAL(5, recorder.sample(1).encoder_increment[0]);
  LONGS_EQUAL(1500, recorder.sample(1).current_ma[0]);
  LONGS_EQUAL(3000, recorder.sample(1).voltage_mv[0]);
  LONGS_EQUAL(2, recorder.ticks_per_sample());
}

TEST(CaptureRecorder, EndsWhenTheStorageIsFull) {
  CHECK_TRUE(recorder.start(1));
  for (int i = 0; i < 6; ++i) {
    tick(static_cast<std::int16_t>(i), 0.0F, 0.0F);
  }
  CHECK(recorder.state() == State::complete);
  LONGS_EQUAL(4, recorder.count());
  LONGS_EQUAL(3, recorder.sample(3).encoder_increment[0]);
}

TEST(CaptureRecorder, ValuesBeyondTheRangeSaturate) {
  CHECK_TRUE(recorder.start(1));
  recorder.record({0, 0, 0}, Vector3f(40.0F, -40.0F, 0.0F), Vector3f(0.0F, 0.0F, 0.0F));
  LONGS_EQUAL(32767, recorder.sample(0).current_ma[0]);
  LONGS_EQUAL(-32768, recorder.sample(0).current_ma[1]);
}

TEST(CaptureRecorder, ANewStartIsANewCapture) {
  CHECK_TRUE(recorder.start(1));
  tick(1, 0.0F, 0.0F);
  recorder.finish();
  CHECK(recorder.state() == State::complete);
  CHECK_TRUE(recorder.start(1));
  LONGS_EQUAL(2, recorder.id());
  LONGS_EQUAL(0, recorder.count());
  CHECK(recorder.state() == State::recording);
}

TEST(CaptureRecorder, WithoutStorageNothingStarts) {
  CaptureRecorder none;
  CHECK_FALSE(none.start(1));
  CHECK(none.state() == State::idle);
}

TEST_GROUP(CaptureInTheTick) {
  AppHarness<> h;
};

TEST(CaptureInTheTick, TheTickRecordsWhatItAppliedAndMeasuredInTheWheelsDirection) {
  h.parameter(Operation::write, ParameterIndex::motor_2_polarity, -1000);
  h.parameter(Operation::write, ParameterIndex::encoder_3_direction, -1000);
  h.enable(kiwi::protocol::DriveMode::open_loop_voltage);
  h.fake.analog.sample().bus_voltage_v = 24.0F;
  CHECK_TRUE(h.app().capture().start(1));
  h.voltages(Vector3f(3.0F, -2.0F, 1.0F));
  h.fake.encoders.advance({10, 20, 30});
  h.fake.analog.sample().motor_current_a = {0.5F, 0.25F, -0.125F};
  h.tick();
  const CaptureRecorder& capture = h.app().capture();
  LONGS_EQUAL(1, capture.count());
  const CaptureSample& s = capture.sample(0);
  LONGS_EQUAL(3000, s.voltage_mv[0]);
  LONGS_EQUAL(-2000, s.voltage_mv[1]);
  LONGS_EQUAL(1000, s.voltage_mv[2]);
  LONGS_EQUAL(500, s.current_ma[0]);
  LONGS_EQUAL(-250, s.current_ma[1]);
  LONGS_EQUAL(-125, s.current_ma[2]);
  LONGS_EQUAL(10, s.encoder_increment[0]);
  LONGS_EQUAL(20, s.encoder_increment[1]);
  LONGS_EQUAL(-30, s.encoder_increment[2]);
}

TEST(CaptureInTheTick, TicksAtRestRecordZeroVoltage) {
  constexpr int kRecordedTicks = 5;
  CHECK_TRUE(h.app().capture().start(1));
  h.tick(kRecordedTicks);
  LONGS_EQUAL(kRecordedTicks, h.app().capture().count());
  LONGS_EQUAL(0, h.app().capture().sample(kRecordedTicks - 1).voltage_mv[0]);
}
