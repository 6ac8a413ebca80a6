// The excitations the drive runs itself, one value per capture sample: voltage
// steps, PRBS and a chirp for the electrical part, a zero-mean motion for the
// mechanical part (a raised-cosine bump of the wheel voltages of one body
// direction, then its negation, so the robot comes back near its start), and
// the commissioning pulses (each motor in turn +U, rest, -U, rest, in the
// proportions of ident's commissioning_voltages: 250, 350, 250, 350 ms). Each
// starts with kQuietSamples at 0 V (the host takes the current-sense offsets
// from them, ident/capture.hpp). Pure functions of the sample index (the
// PRBS: an LFSR from one of three constant states), so the host can compute
// the same sequence.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "kiwi/protocol/frames.hpp"

namespace kiwi::firmware {

using ExcitationWaveform = protocol::ExcitationWaveform;

// How the last run went, as the capture header reports it.
enum class ExcitationResult : std::uint8_t {
  none,  // no run since start-up
  running,
  done,             // the whole waveform ran
  fault,            // a fault or a stop: the drive no longer drove
  over_current,     // a current above over_current_a
  excursion,        // 0.5 m or 1 rad from the start
  stopped_by_host,  // abort
};

struct ExcitationShape {
  ExcitationWaveform waveform = ExcitationWaveform::steps;
  std::uint8_t target = 0;       // electrical: motor 0..2, 3 all; motion: body axis 0 ξ, 1 η, 2 ζ
  float amplitude_v = 0.0F;      // the largest voltage any motor gets
  std::uint32_t samples = 0;     // quiet lead-in included
  float sample_period_s = 0.0F;  // ticks_per_sample x the tick
};

inline constexpr std::uint32_t kQuietSamples = 20;
inline constexpr int kPrbsOrder = 15;  // period 32767 bits
inline constexpr std::uint32_t kPrbsSamplesPerBit = 2;

// Bit n of the maximum-length sequence of x^15 + x^14 + 1 from the all-ones
// state, by stepping the LFSR (a runner calls it with n rising by one; the
// state is the caller's).
class Prbs15 {
 public:
  constexpr bool next_bit() {
    const auto bit = static_cast<std::uint16_t>(((state_ >> 14U) ^ (state_ >> 13U)) & 1U);
    state_ = static_cast<std::uint16_t>(((state_ << 1U) | bit) & 0x7FFFU);
    return bit != 0U;
  }
  // The sequence from bit n on.
  static constexpr Prbs15 from_bit(std::uint32_t n) {
    Prbs15 sequence;
    for (std::uint32_t k = 0; k < n; ++k) {
      sequence.next_bit();
    }
    return sequence;
  }

 private:
  std::uint16_t state_ = 0x7FFFU;
};

// When all three motors run an electrical waveform, each runs its own phase
// of it: through the bus's sag, in-phase transients tie each motor's voltage
// to the others' current changes, for which the fit has no regressor
// (docs/identification.md, "L over CAN at the PWM rate"). Motor m's steps come
// m thirds of a level late; its PRBS is the sequence from bit
// m·kPrbsMotorOffsetBits on (a third of its period: disjoint for the
// 10 922 bits of any run a capture buffer holds, and any two shifts of an
// m-sequence are all but uncorrelated).
inline constexpr std::uint32_t kPrbsMotorOffsetBits = 10922;
inline constexpr std::array<Prbs15, 3> kMotorPrbsStart{Prbs15{}, Prbs15::from_bit(kPrbsMotorOffsetBits),
                                                       Prbs15::from_bit(2 * kPrbsMotorOffsetBits)};

// The wheel-voltage pattern of a body axis: the wheel speeds of the unit twist
// along it, scaled so the largest is 1.
inline Eigen::Vector3f motion_pattern(const Eigen::Matrix3f& wheel_from_twist, std::uint8_t axis) {
  Eigen::Vector3f twist = Eigen::Vector3f::Zero();
  twist(axis < 3 ? axis : 0) = 1.0F;
  const Eigen::Vector3f wheels = wheel_from_twist * twist;
  const float largest = wheels.cwiseAbs().maxCoeff();
  return largest > 0.0F ? Eigen::Vector3f(wheels / largest) : Eigen::Vector3f::Zero();
}

// The shape's value at sample n in [-1, 1] for the electrical waveforms
// (steps, chirp; PRBS comes from Prbs15), or the motion's bump; 0 in the
// quiet lead-in.
inline float excitation_value(const ExcitationShape& shape, std::uint32_t n) {
  if (n < kQuietSamples || n >= shape.samples) {
    return 0.0F;
  }
  const std::uint32_t active = shape.samples - kQuietSamples;
  const std::uint32_t k = n - kQuietSamples;
  const float phase = static_cast<float>(k) / static_cast<float>(active);  // 0 .. 1
  constexpr float kTwoPi = 6.28318530717958647692F;
  switch (shape.waveform) {
    case ExcitationWaveform::steps: {
      // Eight levels, large and small, both signs, each held an eighth. Half
      // the steps keep the sign: a lifted wheel's transient then runs its
      // whole course clear of the friction's sign change (the blocks fit
      // sees its inertia there), where a reversal hides most of it.
      constexpr float kLevels[8] = {1.0F, 0.5F, -1.0F, -0.5F, 0.25F, 0.75F, -0.25F, -0.75F};
      return kLevels[(k * 8U) / active];
    }
    case ExcitationWaveform::chirp: {
      // Linear from one period over the run to an eighth of the sample rate.
      const float duration_s = static_cast<float>(active) * shape.sample_period_s;
      const float f0_hz = 1.0F / duration_s;
      const float f1_hz = 0.125F / shape.sample_period_s;
      const float t_s = static_cast<float>(k) * shape.sample_period_s;
      return std::sin(kTwoPi * (f0_hz * t_s + 0.5F * (f1_hz - f0_hz) * t_s * t_s / duration_s));
    }
    case ExcitationWaveform::motion: {
      // Out along the axis in the first half, back in the second.
      const float half = phase < 0.5F ? phase * 2.0F : phase * 2.0F - 1.0F;
      const float bump = 0.5F * (1.0F - std::cos(kTwoPi * half));
      return phase < 0.5F ? bump : -bump;
    }
    case ExcitationWaveform::pulses: {
      const std::uint32_t slot = active / 3U;
      if (slot == 0 || k >= 3U * slot) {
        return 0.0F;
      }
      const std::uint32_t in = ((k % slot) * 24U) / slot;  // 24ths of the motor's turn
      return in < 5U ? 1.0F : (in < 12U ? 0.0F : (in < 17U ? -1.0F : 0.0F));
    }
    case ExcitationWaveform::prbs:
    case ExcitationWaveform::host:
      break;
  }
  return 0.0F;
}

// The sample of the shape motor m plays at sample n: of all three motors'
// steps, m thirds of a level later (its quiet lead-in as much longer, its
// last level as much shorter; a run of fewer than 24 active samples has no
// whole sample to stagger by, and its motors step together); otherwise n.
inline std::uint32_t motor_sample(const ExcitationShape& shape, std::size_t motor, std::uint32_t n) {
  if (shape.waveform != ExcitationWaveform::steps || shape.target != 3 || shape.samples <= kQuietSamples) {
    return n;
  }
  const std::uint32_t delay = static_cast<std::uint32_t>(motor) * (shape.samples - kQuietSamples) / 24U;
  return n >= delay ? n - delay : 0U;
}

// The motor the pulses drive at sample n (0..2).
inline std::uint8_t pulse_motor(const ExcitationShape& shape, std::uint32_t n) {
  const std::uint32_t slot = (shape.samples - kQuietSamples) / 3U;
  if (n < kQuietSamples || slot == 0) {
    return 0;
  }
  const std::uint32_t motor = (n - kQuietSamples) / slot;
  return static_cast<std::uint8_t>(motor > 2U ? 2U : motor);
}

}  // namespace kiwi::firmware
