// A board whose motors, encoders, current sensors and CAN peer are simulated:
// every HAL interface the drive application uses, backed by the plant
// simulator and its H-bridges (kiwi/control/h_bridge.hpp) and fixed-size buffers. The same
// header runs on the emulated Cortex-M targets and on the host, so the two
// produce the same trajectory. The console comes from the real board; the
// application's clock is simulated time (one tick period per plant period, as
// kiwi-fw's lock-step HIL), so what the application does cannot depend on how
// fast the target is: the instruction counts are measured beside it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "kiwi/control/h_bridge.hpp"
#include "kiwi/control/plant_simulator.hpp"
#include "kiwi/firmware/float_bits.hpp"
#include "kiwi/hal/board.hpp"

namespace kiwi::closed_loop {

// A fixed-capacity FIFO of CAN frames; full means the frame is dropped.
template <std::size_t Capacity>
class FrameQueue {
 public:
  bool push(const hal::CanFrame& frame) {
    if (count_ == Capacity) {
      return false;
    }
    frames_[(head_ + count_) % Capacity] = frame;
    ++count_;
    return true;
  }
  bool pop(hal::CanFrame& frame) {
    if (count_ == 0) {
      return false;
    }
    frame = frames_[head_];
    head_ = (head_ + 1) % Capacity;
    --count_;
    return true;
  }
  [[nodiscard]] std::size_t size() const { return count_; }

 private:
  std::array<hal::CanFrame, Capacity> frames_{};
  std::size_t head_ = 0;
  std::size_t count_ = 0;
};

// Simulated time: stands still during a tick (a tick never overruns), one
// period per advance().
class SimulatedClock final : public hal::MonotonicClock {
 public:
  SimulatedClock(std::uint32_t period_us, std::uint32_t cycles_per_us)
      : period_us_(period_us), cycles_per_us_(cycles_per_us) {}
  void advance() { now_us_ += period_us_; }
  [[nodiscard]] std::uint64_t now_us() const override { return now_us_; }
  [[nodiscard]] std::uint32_t cycle_count() const override {
    return static_cast<std::uint32_t>(now_us_ * cycles_per_us_);
  }

 private:
  std::uint64_t now_us_ = 0;
  std::uint32_t period_us_;
  std::uint32_t cycles_per_us_;
};

class SimulatedBoard final : public hal::PwmOutput,
                             public hal::QuadratureEncoders,
                             public hal::AnalogInputs,
                             public hal::CanBus,
                             public hal::TickSource,
                             public hal::Watchdog,
                             public hal::FlashPages,
                             public hal::DriverLines {
 public:
  using Plant = control::PlantSimulator<float>;
  static constexpr std::size_t kFlashPageBytes = 2048;

  SimulatedBoard(Plant& plant, std::uint32_t period_us, std::uint32_t cycles_per_us, hal::Console& console)
      : plant_(plant), clock_(period_us, cycles_per_us), console_(console) {
    flash_.fill(0xFF);
  }

  [[nodiscard]] hal::Board board() {
    return hal::Board{*this, *this, *this, *this, clock_, *this, *this, *this, *this, console_};
  }
  // The same parts by their own (final) types, for the tick's direct calls.
  using TickParts = hal::TickParts<SimulatedBoard, SimulatedBoard, SimulatedBoard, SimulatedClock,
                                   SimulatedBoard, SimulatedBoard>;
  [[nodiscard]] TickParts tick_parts() { return TickParts{*this, *this, *this, clock_, *this, *this}; }

  // One PWM period of the plant with the bridges as the last tick left them:
  // open in coast or with the gate driver disabled.
  void advance_plant() {
    const bool open = mode_ == hal::BridgeMode::coast || !enabled_;
    control::set_bridges(
        plant_,
        mode_ == hal::BridgeMode::drive ? Plant::Vector(duty_[0], duty_[1], duty_[2]) : Plant::Vector::Zero(),
        {open, open, open});
    plant_.advance();
    clock_.advance();
  }

  // The simulated CAN peer: frames to the drive, frames from it.
  bool deliver(const hal::CanFrame& frame) { return to_drive_.push(frame); }
  bool take_sent(hal::CanFrame& frame) { return from_drive_.pop(frame); }
  [[nodiscard]] std::uint32_t watchdog_kicks() const { return watchdog_kicks_; }
  [[nodiscard]] std::uint32_t frames_dropped() const { return frames_dropped_; }

  // PwmOutput
  void set_duties(const std::array<float, 3>& duty) override {
    for (std::size_t w = 0; w < 3; ++w) {
      const float d = duty[w];
      // Clamped, NaN -> 0; compared on the bits without an FPU, as the tick does.
      duty_[w] = firmware::magnitude_above(d, 1.0F) ? (firmware::above(d, 0.0F) ? 1.0F : -1.0F)
                                                    : (firmware::is_finite(d) ? d : 0.0F);
    }
  }
  void set_mode(hal::BridgeMode mode) override { mode_ = mode; }
  [[nodiscard]] hal::BridgeMode mode() const override { return mode_; }

  // QuadratureEncoders
  [[nodiscard]] std::array<std::uint16_t, 3> counts() const override { return plant_.encoder_counts(); }

  // AnalogInputs
  [[nodiscard]] hal::AnalogSample latest() const override {
    hal::AnalogSample sample;
    const auto& current = plant_.measured_currents_a();
    sample.motor_current_a = {current(0), current(1), current(2)};
    sample.bus_voltage_v = plant_.bus_voltage_v();
    sample.current_sensing_available = true;
    return sample;
  }

  // CanBus
  bool send(const hal::CanFrame& frame) override {
    if (!from_drive_.push(frame)) {
      ++frames_dropped_;
      return false;
    }
    return true;
  }
  bool receive(hal::CanFrame& frame) override { return to_drive_.pop(frame); }
  bool set_filters(const hal::CanFilter* filters, std::size_t count) override {
    return count <= 28 && (count == 0 || filters != nullptr);
  }
  [[nodiscard]] hal::CanBusState state() const override { return hal::CanBusState::error_active; }
  [[nodiscard]] hal::CanErrorCounters error_counters() const override { return {}; }
  void request_recovery() override {}

  // TickSource: the run loop calls on_tick() itself, once per simulated period.
  void start(std::uint32_t period_us, hal::TickHandler&) override { period_us_ = period_us; }
  void stop() override {}
  [[nodiscard]] std::uint32_t period_us() const override { return period_us_; }

  // Watchdog
  void start(std::uint32_t) override { watchdog_started_ = true; }
  void kick() override { ++watchdog_kicks_; }
  [[nodiscard]] bool caused_last_reset() const override { return false; }

  // FlashPages: two pages in RAM, with flash semantics (programming only clears bits).
  [[nodiscard]] std::size_t page_size() const override { return kFlashPageBytes; }
  bool erase(std::size_t page) override {
    if (page >= kPageCount) {
      return false;
    }
    std::memset(flash_.data() + page * kFlashPageBytes, 0xFF, kFlashPageBytes);
    return true;
  }
  bool write(std::size_t page, std::size_t offset, const std::uint8_t* bytes, std::size_t count) override {
    if (page >= kPageCount || offset + count > kFlashPageBytes) {
      return false;
    }
    for (std::size_t i = 0; i < count; ++i) {
      flash_[page * kFlashPageBytes + offset + i] &= bytes[i];
    }
    return true;
  }
  bool read(std::size_t page, std::size_t offset, std::uint8_t* bytes, std::size_t count) const override {
    if (page >= kPageCount || offset + count > kFlashPageBytes) {
      return false;
    }
    std::memcpy(bytes, flash_.data() + page * kFlashPageBytes + offset, count);
    return true;
  }

  // DriverLines
  void set_enable(bool enabled) override { enabled_ = enabled; }
  [[nodiscard]] bool fault_asserted() const override { return false; }

 private:
  Plant& plant_;
  SimulatedClock clock_;
  hal::Console& console_;
  std::array<float, 3> duty_{};
  hal::BridgeMode mode_ = hal::BridgeMode::coast;
  bool enabled_ = false;
  FrameQueue<16> to_drive_;
  FrameQueue<64> from_drive_;
  std::uint32_t frames_dropped_ = 0;
  std::uint32_t period_us_ = 0;
  bool watchdog_started_ = false;
  std::uint32_t watchdog_kicks_ = 0;
  std::array<std::uint8_t, kPageCount * kFlashPageBytes> flash_{};
};

}  // namespace kiwi::closed_loop
