// The excitation the drive runs itself, and the tick's one hook into the
// capture. A CaptureRequest `excite` starts a run in operation enabled,
// open-loop voltage mode: the capture starts, and every tick the runner sets the next
// voltage (excitation.hpp) as the open-loop reference. The run is bounded:
//   - a current above over_current_a ends it at the tick that reads it,
//   - any fault or stop (the drive no longer driving) ends it in its tick;
//     a controlled stop (command timeout, emergency or quick stop) of a
//     motion run brakes the robot to rest through the controller,
//   - a run of the floor waveforms (motion, pulses, host) ends where the
//     robot, braked from its twist, would come to rest more than 0.5 m or
//     1 rad (odometry) from its start, and the controller then brakes it to
//     rest (at 0 V a robot rolls on for metres); steps, PRBS and chirp are
//     for lifted wheels, whose odometry is no position,
//   - the command timeout still applies: the host keeps sending
//     VoltageCommand frames (their voltages are ignored during the run,
//     except for the host waveform, which only records).
// An ended run leaves 0 V (after an excursion, once braked to rest) and the
// capture complete (what it recorded so far).
#pragma once

#include <Eigen/Core>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>

#include "kiwi/firmware/app_config.hpp"
#include "kiwi/firmware/capture_recorder.hpp"
#include "kiwi/firmware/excitation.hpp"
#include "kiwi/firmware/frame_sender.hpp"
#include "kiwi/firmware/motion_command.hpp"
#include "kiwi/firmware/odometry.hpp"
#include "kiwi/firmware/parameter_server.hpp"
#include "kiwi/firmware/state_machine.hpp"
#include "kiwi/model/odometry.hpp"
#include "kiwi/protocol/frames.hpp"

namespace kiwi::firmware {

// What a tick hands the capture and the runner.
struct TickSignals {
  const std::array<std::int16_t, 3>& encoder_increment;
  const Eigen::Vector3f& current_a;
  const Eigen::Vector3f& applied_v;
  bool driving = false;  // the drive drives this tick and is not stopping
};

class ExcitationRun {
 public:
  static constexpr float kMaxDistanceM = 0.5F;
  static constexpr float kMaxHeadingRad = 1.0F;
  // The braking the bound plans with: half what the parameter set's current
  // limit gives, so a robot up to twice as heavy as its model (the one being
  // identified) still comes to rest inside.
  static constexpr float kPlannedBrakeFraction = 0.5F;

  ExcitationRun(CaptureRecorder& capture, MotionCommand& motion, const DriveStateMachine& state_machine,
                const Eigen::Matrix3f& wheel_from_twist, const AppConfig& config)
      : capture_(capture),
        motion_(motion),
        state_machine_(state_machine),
        wheel_from_twist_(wheel_from_twist),
        tick_period_us_(config.tick_period_us),
        pitch_radius_m_(static_cast<float>(config.geometry.pitch_radius_m)),
        planned_brake_decel_m_s2_(kPlannedBrakeFraction * config.full_current_decel_m_s2) {}

  // An excite or abort request (CaptureRequest); false when refused (and
  // counted). An excitation runs only operation enabled in open-loop voltage,
  // and not while an excursion's brake holds.
  bool command(const protocol::CaptureRequest& message, const DriveLimits& limits,
               BadInputCounters& bad_input) {
    if (static_cast<protocol::CaptureOperation>(message.operation) == protocol::CaptureOperation::abort) {
      if (running_) {
        end(ExcitationResult::stopped_by_host);
      }
      return true;
    }
    const bool open_loop_enabled = state_machine_.state() == DriveState::operation_enabled &&
                                   motion_.mode() == protocol::DriveMode::open_loop_voltage;
    // Nor while an excursion's brake holds the wheels: a run starts at rest.
    if (!open_loop_enabled || running_ || motion_.braking()) {
      count(bad_input.wrong_state);
      return false;
    }
    if (message.ticks_per_sample == 0) {
      count(bad_input.out_of_range);
      return false;
    }
    ExcitationShape shape;
    shape.waveform = static_cast<ExcitationWaveform>(message.waveform);
    shape.target = message.target;
    shape.amplitude_v = message.amplitude_v;
    const std::uint64_t sample_us = static_cast<std::uint64_t>(tick_period_us_) * message.ticks_per_sample;
    shape.samples = static_cast<std::uint32_t>(static_cast<std::uint64_t>(std::lround(message.duration_ms)) *
                                               1000U / sample_us);
    shape.sample_period_s = static_cast<float>(sample_us) * 1e-6F;
    if (shape.amplitude_v > limits.max_motor_voltage || shape.samples <= kQuietSamples ||
        shape.samples > capture_.capacity() ||
        (shape.waveform == ExcitationWaveform::motion && shape.target > 2)) {
      count(bad_input.out_of_range);
      return false;
    }
    if (!capture_.start(message.ticks_per_sample)) {
      count(bad_input.wrong_state);  // this image has no capture buffer
      return false;
    }
    shape_ = shape;
    pattern_ = motion_pattern(wheel_from_twist_, shape.target);
    on_floor_ = shape.waveform == ExcitationWaveform::motion ||
                shape.waveform == ExcitationWaveform::pulses || shape.waveform == ExcitationWaveform::host;
    for (std::size_t m = 0; m < 3; ++m) {
      prbs_[m] = shape.target == 3 ? kMotorPrbsStart[m] : Prbs15{};
    }
    prbs_level_ = {};
    ticks_per_sample_ = message.ticks_per_sample;
    over_current_a_ = limits.safety.over_current_a;
    next_tick_ = 0;
    running_ = true;
    runs_started_.store(runs_started_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
    result_ = ExcitationResult::running;
    excite(0);
    return true;
  }

  // The tick's hook: records, then checks the bounds and sets the next voltage.
  void tick(const TickSignals& signals) {
    capture_.record(signals.encoder_increment, signals.current_a, signals.applied_v);
    if (!running_) {
      return;
    }
    if (!signals.driving) {
      end(ExcitationResult::fault);
      // A controlled stop (command timeout, emergency or quick stop) of a run
      // that is on the floor by its waveform brakes too; pulses and the
      // host's waveform may run lifted, and the controller's model is the
      // robot on the floor.
      if (shape_.waveform == ExcitationWaveform::motion) {
        motion_.brake();
      }
      return;
    }
    if (signals.current_a.cwiseAbs().maxCoeff() > over_current_a_ || !signals.current_a.allFinite()) {
      end(ExcitationResult::over_current);
      return;
    }
    if (on_floor_ &&
        excursion_run_.load(std::memory_order_acquire) == runs_started_.load(std::memory_order_relaxed)) {
      end(ExcitationResult::excursion);
      motion_.brake();
      return;
    }
    ++next_tick_;
    const std::uint32_t sample = next_tick_ / ticks_per_sample_;
    if (sample >= shape_.samples || capture_.state() != CaptureRecorder::State::recording) {
      end(ExcitationResult::done);
      return;
    }
    if (next_tick_ % ticks_per_sample_ == 0) {
      excite(sample);
    }
  }

  // The main loop's bound, on each integrated pose and the body twist of the
  // same hand-over (the main loop's, not the tick's): a run ends at the tick
  // after the robot, braked at the planned deceleration, would stop too far
  // from where the run started. Braked along its twist, it comes to rest
  // twist·|twist|/(2a) further on (|·| the weighted norm ‖(ξ̇, η̇, l·φ̇z)‖);
  // without a known deceleration the pose alone is checked.
  void check_excursion(const Pose& pose, const Vector3f& body_twist) {
    const std::uint32_t run = runs_started_.load(std::memory_order_acquire);
    if (run != pose_run_) {
      pose_run_ = run;
      start_pose_ = pose;
      return;
    }
    // In float (the image has sinf and cosf already): a braking distance
    // needs no more, and only the pose differences are taken in double.
    const float rim_m_s = pitch_radius_m_ * body_twist(2);
    const float speed_m_s = std::sqrt(body_twist.head<2>().squaredNorm() + rim_m_s * rim_m_s);
    const float braking_s =
        planned_brake_decel_m_s2_ > 0.0F ? speed_m_s / (2.0F * planned_brake_decel_m_s2_) : 0.0F;
    const auto heading_rad = static_cast<float>(model::wrap_angle(pose.heading_rad));
    const float c = std::cos(heading_rad);
    const float s = std::sin(heading_rad);
    const double dx =
        pose.x_m - start_pose_.x_m + static_cast<double>((c * body_twist(0) - s * body_twist(1)) * braking_s);
    const double dy =
        pose.y_m - start_pose_.y_m + static_cast<double>((s * body_twist(0) + c * body_twist(1)) * braking_s);
    const double dheading = model::wrap_angle(pose.heading_rad - start_pose_.heading_rad +
                                              static_cast<double>(body_twist(2) * braking_s));
    if (dx * dx + dy * dy > static_cast<double>(kMaxDistanceM * kMaxDistanceM) ||
        std::fabs(dheading) > static_cast<double>(kMaxHeadingRad)) {
      excursion_run_.store(run, std::memory_order_release);
    }
  }

  [[nodiscard]] bool running() const { return running_; }
  // Whether tick() has anything to do (a run, or a capture recording); the
  // tick skips the call otherwise.
  [[nodiscard]] bool busy() const {
    return running_ || capture_.state() == CaptureRecorder::State::recording;
  }
  [[nodiscard]] ExcitationResult result() const { return result_; }

 private:
  void excite(std::uint32_t sample) {
    if (shape_.waveform == ExcitationWaveform::host) {
      return;  // the host's own voltage frames drive
    }
    Eigen::Vector3f voltage_v = Eigen::Vector3f::Zero();
    if (shape_.waveform == ExcitationWaveform::motion) {
      voltage_v = shape_.amplitude_v * excitation_value(shape_, sample) * pattern_;
    } else if (shape_.waveform == ExcitationWaveform::pulses) {
      voltage_v(pulse_motor(shape_, sample)) = shape_.amplitude_v * excitation_value(shape_, sample);
    } else {
      const bool prbs = shape_.waveform == ExcitationWaveform::prbs;
      const bool next_bit =
          prbs && sample >= kQuietSamples && (sample - kQuietSamples) % kPrbsSamplesPerBit == 0;
      // One evaluation for every motor that plays this sample (a chirp's sine once).
      const float in_phase = prbs ? 0.0F : excitation_value(shape_, sample);
      for (std::size_t m = 0; m < 3; ++m) {
        if (shape_.target != 3 && shape_.target != m) {
          continue;
        }
        if (next_bit) {
          prbs_level_[m] = prbs_[m].next_bit() ? 1.0F : -1.0F;
        }
        const std::uint32_t played = motor_sample(shape_, m, sample);
        const float value =
            prbs ? prbs_level_[m] : (played == sample ? in_phase : excitation_value(shape_, played));
        voltage_v(static_cast<Eigen::Index>(m)) = shape_.amplitude_v * value;
      }
    }
    motion_.excite(voltage_v);
  }

  void end(ExcitationResult result) {
    running_ = false;
    result_ = result;
    motion_.end_excitation();
    capture_.finish();
  }

  CaptureRecorder& capture_;
  MotionCommand& motion_;
  const DriveStateMachine& state_machine_;
  const Eigen::Matrix3f& wheel_from_twist_;
  std::uint32_t tick_period_us_;
  float pitch_radius_m_;
  float planned_brake_decel_m_s2_;  // weighted twist norm; 0: not known
  ExcitationShape shape_;
  Eigen::Vector3f pattern_ = Eigen::Vector3f::Zero();
  std::array<Prbs15, 3> prbs_{};
  std::array<float, 3> prbs_level_{};  // 0 V in the quiet lead-in
  float over_current_a_ = 0.0F;
  std::uint32_t ticks_per_sample_ = 1;
  std::uint32_t next_tick_ = 0;
  std::atomic<std::uint32_t> runs_started_{0};   // the CAN poll's, read by the main loop
  std::atomic<std::uint32_t> excursion_run_{0};  // the main loop's: the run that went too far
  std::uint32_t pose_run_ = 0;                   // the main loop's: the run start_pose_ is of
  Pose start_pose_{};
  bool running_ = false;
  bool on_floor_ = true;  // the run's waveform is a floor one: bounded by the excursion
  ExcitationResult result_ = ExcitationResult::none;
};

}  // namespace kiwi::firmware
