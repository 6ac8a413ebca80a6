// Current-sense offset (amplifier and ADC reference error, tens of mA),
// learnt while a motor cannot carry current and subtracted before the
// observer. Left in, the observer reads it as a constant torque, and the
// controller answers with a small current dither that grows the speed-estimate
// error over the first half minute at top speed (docs/control.md, long-run).
//
// A reading counts as currentless when the bridge is open and the wheel turns
// too slowly for its back-EMF to forward-bias the body diodes: the caller
// decides that (the firmware's safety sample has the same notion). Samples are
// averaged in blocks; each full block replaces the estimate, so a sensor that
// drifts with temperature is followed while the drive is disabled.
//
// Pure C++, no heap: used by the firmware (float) and by kiwi-sim (double).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace kiwi::control {

template <typename Scalar>
class CurrentOffsetEstimator {
 public:
  // Residual offset σ/√N: 0.6 mA at the 20 mA noise of ethon-realistic.csv;
  // a block takes 51 ms at 20 kHz, 1 s at the 1 kHz HIL rate.
  static constexpr std::uint32_t kSamplesPerEstimate = 1024;
  static constexpr std::size_t kWheels = 3;

  void add_currentless_sample(std::size_t wheel, Scalar reading_a) {
    sum_a_[wheel] += reading_a;
    if (++count_[wheel] == kSamplesPerEstimate) {
      offset_a_[wheel] = sum_a_[wheel] / static_cast<Scalar>(kSamplesPerEstimate);
      calibrated_[wheel] = true;
      sum_a_[wheel] = Scalar(0);
      count_[wheel] = 0;
    }
  }

  // A partial block is dropped when the motor starts carrying current: its
  // samples are still valid, but mixing blocks across runs gains nothing.
  void restart_block(std::size_t wheel) {
    sum_a_[wheel] = Scalar(0);
    count_[wheel] = 0;
  }

  [[nodiscard]] bool calibrated(std::size_t wheel) const { return calibrated_[wheel]; }
  // Zero until the first block is complete.
  [[nodiscard]] Scalar offset_a(std::size_t wheel) const { return offset_a_[wheel]; }
  [[nodiscard]] Scalar corrected_a(std::size_t wheel, Scalar reading_a) const {
    return reading_a - offset_a_[wheel];
  }
  // All three readings of an Eigen vector indexed by wheel, in place.
  template <typename Vector>
  void correct(Vector& readings_a) const {
    for (std::size_t w = 0; w < kWheels; ++w) {
      auto& reading_a = readings_a(static_cast<typename Vector::Index>(w));
      reading_a = corrected_a(w, reading_a);
    }
  }

  void reset() { *this = CurrentOffsetEstimator{}; }

 private:
  std::array<Scalar, kWheels> sum_a_{};
  std::array<Scalar, kWheels> offset_a_{};
  std::array<std::uint32_t, kWheels> count_{};
  std::array<bool, kWheels> calibrated_{};
};

}  // namespace kiwi::control
