// The drive-side capture buffer: records the tick's applied voltages, motor
// currents and encoder increments into storage the composition root owns
// (fixed size per board, no heap), one sample every ticks_per_sample ticks.
// A decimated sample holds the voltage applied at its tick, the mean of the
// currents and the sum of the increments read since the sample before, the
// record ident/capture.hpp describes. Recording ends when the storage is full
// or the run finishes it; a new start forgets the old capture.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "kiwi/firmware/capture_sample.hpp"

namespace kiwi::firmware {

class CaptureRecorder {
 public:
  enum class State : std::uint8_t { idle, recording, complete };

  CaptureRecorder() = default;
  explicit CaptureRecorder(std::span<CaptureSample> storage) : storage_(storage) {}

  // Starts a new capture (a new id); false without storage.
  bool start(std::uint8_t ticks_per_sample) {
    if (storage_.empty() || ticks_per_sample == 0) {
      return false;
    }
    id_ = static_cast<std::uint8_t>(id_ == 255U ? 1U : id_ + 1U);  // 0: no capture yet
    ticks_per_sample_ = ticks_per_sample;
    count_ = 0;
    clear_sums();
    state_ = State::recording;
    return true;
  }

  // The tick's hook; does nothing unless recording.
  void record(const std::array<std::int16_t, 3>& increment, const Eigen::Vector3f& current_a,
              const Eigen::Vector3f& applied_v) {
    if (state_ != State::recording) {
      return;
    }
    for (std::size_t c = 0; c < 3; ++c) {
      increment_sum_[c] += increment[c];
      current_sum_a_[c] += current_a(static_cast<Eigen::Index>(c));
    }
    ++ticks_summed_;
    // The first sample is taken at once; each later one ticks_per_sample ticks on.
    if (count_ != 0 && ticks_summed_ < ticks_per_sample_) {
      return;
    }
    CaptureSample& sample = storage_[count_];
    const float ticks = static_cast<float>(ticks_summed_);
    for (std::size_t c = 0; c < 3; ++c) {
      sample.voltage_mv[c] = milli_of(applied_v(static_cast<Eigen::Index>(c)));
      sample.current_ma[c] = milli_of(current_sum_a_[c] / ticks);
      sample.encoder_increment[c] = saturated(increment_sum_[c]);
    }
    clear_sums();
    if (++count_ == storage_.size()) {
      state_ = State::complete;
    }
  }

  void finish() {
    if (state_ == State::recording) {
      state_ = State::complete;
    }
  }

  [[nodiscard]] State state() const { return state_; }
  [[nodiscard]] std::uint8_t id() const { return id_; }
  [[nodiscard]] std::uint8_t ticks_per_sample() const { return ticks_per_sample_; }
  [[nodiscard]] std::size_t capacity() const { return storage_.size(); }
  [[nodiscard]] std::size_t count() const { return count_; }
  [[nodiscard]] const CaptureSample& sample(std::size_t index) const { return storage_[index]; }

 private:
  static std::int16_t saturated(std::int32_t value) {
    return static_cast<std::int16_t>(value > 32767 ? 32767 : (value < -32768 ? -32768 : value));
  }

  void clear_sums() {
    increment_sum_ = {};
    current_sum_a_ = {};
    ticks_summed_ = 0;
  }

  std::span<CaptureSample> storage_;
  std::array<std::int32_t, 3> increment_sum_{};
  std::array<float, 3> current_sum_a_{};
  std::size_t count_ = 0;
  std::uint32_t ticks_summed_ = 0;
  State state_ = State::idle;
  std::uint8_t id_ = 0;
  std::uint8_t ticks_per_sample_ = 1;
};

}  // namespace kiwi::firmware
