#include "plant_link.hpp"

#include <algorithm>
#include <cmath>

#include "kiwi/board/watched_timeout.hpp"
#include "kiwi/protocol/frames.hpp"

namespace kiwi::hil {
namespace {

hal::BridgeMode bridge_mode_from_code(std::uint8_t code) {
  switch (static_cast<protocol::BridgeModeCode>(code)) {
    case protocol::BridgeModeCode::drive:
      return hal::BridgeMode::drive;
    case protocol::BridgeModeCode::brake:
      return hal::BridgeMode::brake;
    default:
      return hal::BridgeMode::coast;
  }
}

}  // namespace

PlantLink::PlantLink(board::SocketCan& bus, std::uint8_t node_id, const hal::MonotonicClock& wall_clock)
    : bus_(bus), node_id_(node_id), wall_clock_(wall_clock) {
  // The plant listens to its drive's actuator frames only.
  const auto actuator = protocol::plant_acceptance_filters(node_id);
  bus_.set_filters(actuator.data(), actuator.size());
}

void PlantLink::send_sample(const SensorSample& sample, std::uint8_t sequence) {
  protocol::HilSensorEncoders encoders;
  encoders.encoder_count_1 = sample.encoder_counts[0];
  encoders.encoder_count_2 = sample.encoder_counts[1];
  encoders.encoder_count_3 = sample.encoder_counts[2];
  encoders.sequence = sequence;
  encoders.currents_valid = sample.currents_valid;
  protocol::HilSensorAnalog analog;
  analog.motor_current_1_a = sample.motor_current_a[0];
  analog.motor_current_2_a = sample.motor_current_a[1];
  analog.motor_current_3_a = sample.motor_current_a[2];
  analog.bus_voltage_v = sample.bus_voltage_v;
  analog.sequence = sequence;
  hal::CanFrame frame;
  // Saturation (a current beyond ±32 A) is what a real ADC would do too.
  protocol::encode(encoders, node_id_, frame);
  if (!bus_.send(frame)) {
    ++statistics_.send_failures;
  }
  protocol::encode(analog, node_id_, frame);
  if (!bus_.send(frame)) {
    ++statistics_.send_failures;
  }
}

PlantLink::Answer PlantLink::read_answer(ActuatorCommand& answer) {
  Answer result = Answer::none;
  hal::CanFrame frame;
  while (bus_.receive(frame)) {
    protocol::HilActuator actuator;
    if (protocol::decode(frame, actuator) != protocol::DecodeStatus::ok) {
      ++statistics_.undecodable;
      continue;
    }
    if (in_flight_ && !answered_ && actuator.sequence == sequence_) {
      if (drop_next_answer_) {
        drop_next_answer_ = false;
        ++statistics_.answers_dropped;
        continue;
      }
      answer.duty = {actuator.duty_1, actuator.duty_2, actuator.duty_3};
      answer.mode = bridge_mode_from_code(actuator.bridge_mode);
      answered_ = true;
      result = Answer::current;
      // The first answer includes the drive's start-up: not a round trip.
      if (statistics_.exchanges > 0) {
        const std::uint64_t round_trip = wall_clock_.now_us() - sent_at_us_;
        round_trips_us_.push_back(
            static_cast<std::uint32_t>(std::min<std::uint64_t>(round_trip, UINT32_MAX)));
      }
      ++statistics_.exchanges;
    } else if (actuator.sequence == sequence_ ||
               actuator.sequence == static_cast<std::uint8_t>(sequence_ - 1)) {
      ++statistics_.late_duplicates;  // the answer to a retransmit of a sample already done
    } else {
      ++statistics_.out_of_order;
    }
  }
  return result;
}

bool PlantLink::exchange(const SensorSample& sample, ActuatorCommand& answer,
                         std::uint32_t retransmit_after_us, std::uint64_t give_up_after_us) {
  constexpr std::uint64_t kMsUs = 1000;
  constexpr std::uint64_t kLongestSleepUs = board::lockstep::kLongestSleepMs * kMsUs;
  publish(sample);
  board::WatchedTimeout retransmit{retransmit_after_us, board::lockstep::kLongestCountedGapMs * kMsUs,
                                   sent_at_us_};
  retransmit.restart(sent_at_us_);
  for (;;) {
    if (read_answer(answer) == Answer::current) {
      return true;
    }
    const std::uint64_t now = wall_clock_.now_us();
    if (now - sent_at_us_ >= give_up_after_us) {
      return false;
    }
    if (retransmit.expired(now)) {
      // Before the first answer the drive may simply not be up yet.
      ++(statistics_.exchanges > 0 ? statistics_.retransmits : statistics_.startup_offers);
      send_sample(sample, sequence_);
      retransmit.restart(now);
    }
    // Short sleeps, so that the retransmit timeout counts only time awake.
    bus_.wait_readable(
        static_cast<std::int64_t>(std::min<std::uint64_t>(retransmit_after_us, kLongestSleepUs)));
  }
}

void PlantLink::publish(const SensorSample& sample) {
  if (in_flight_) {
    sequence_ = static_cast<std::uint8_t>(sequence_ + 1);
  }
  in_flight_ = true;
  answered_ = false;
  sent_at_us_ = wall_clock_.now_us();
  send_sample(sample, sequence_);
}

bool PlantLink::take_answer(ActuatorCommand& answer) {
  return read_answer(answer) == Answer::current;
}

LatencySummary summarize(std::vector<std::uint32_t> samples_us) {
  LatencySummary summary;
  summary.count = samples_us.size();
  if (samples_us.empty()) {
    return summary;
  }
  std::sort(samples_us.begin(), samples_us.end());
  const auto at = [&](double quantile) {
    const auto index =
        static_cast<std::size_t>(std::lround(quantile * static_cast<double>(samples_us.size() - 1)));
    return samples_us[std::min(index, samples_us.size() - 1)];
  };
  summary.median_us = at(0.5);
  summary.p99_us = at(0.99);
  summary.max_us = samples_us.back();
  return summary;
}

}  // namespace kiwi::hil
