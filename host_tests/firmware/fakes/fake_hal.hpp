// Fakes for every HAL interface, linked in place of a board. Each records
// what the application did and lets a test set what the hardware reports.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "kiwi/hal/board.hpp"

namespace kiwi::fakes {

class FakePwm final : public hal::PwmOutput {
 public:
  void set_duties(const std::array<float, 3>& duty) override { duty_ = duty; }
  void set_mode(hal::BridgeMode mode) override { mode_ = mode; }
  [[nodiscard]] hal::BridgeMode mode() const override { return mode_; }
  [[nodiscard]] const std::array<float, 3>& duty() const { return duty_; }

 private:
  std::array<float, 3> duty_{};
  hal::BridgeMode mode_ = hal::BridgeMode::drive;  // power-on state is not trusted: begin() must set it
};

class FakeEncoders final : public hal::QuadratureEncoders {
 public:
  [[nodiscard]] std::array<std::uint16_t, 3> counts() const override { return counts_; }
  std::array<std::uint16_t, 3>& counts_ref() { return counts_; }
  void advance(const std::array<int, 3>& delta) {
    for (std::size_t w = 0; w < 3; ++w) {
      counts_[w] = static_cast<std::uint16_t>(counts_[w] + delta[w]);
    }
  }

 private:
  std::array<std::uint16_t, 3> counts_{};
};

class FakeAnalog final : public hal::AnalogInputs {
 public:
  [[nodiscard]] hal::AnalogSample latest() const override { return sample_; }
  hal::AnalogSample& sample() { return sample_; }

 private:
  hal::AnalogSample sample_{{0.0F, 0.0F, 0.0F}, 24.0F, true};
};

class FakeCan final : public hal::CanBus {
 public:
  bool send(const hal::CanFrame& frame) override {
    if (refuse_sends_) {
      return false;
    }
    sent_.push_back(frame);
    return true;
  }
  bool receive(hal::CanFrame& frame) override {
    if (inbox_.empty()) {
      return false;
    }
    frame = inbox_.front();
    inbox_.pop_front();
    return true;
  }
  bool set_filters(const hal::CanFilter* filters, std::size_t count) override {
    filters_.assign(filters, filters + count);
    return true;
  }
  [[nodiscard]] hal::CanBusState state() const override { return state_; }
  [[nodiscard]] hal::CanErrorCounters error_counters() const override { return errors_; }
  void request_recovery() override { ++recovery_requests_; }

  void deliver(const hal::CanFrame& frame) { inbox_.push_back(frame); }
  std::vector<hal::CanFrame>& sent() { return sent_; }
  [[nodiscard]] const std::vector<hal::CanFilter>& filters() const { return filters_; }
  void set_state(hal::CanBusState state) { state_ = state; }
  void set_error_counters(hal::CanErrorCounters errors) { errors_ = errors; }
  void refuse_sends(bool refuse) { refuse_sends_ = refuse; }
  [[nodiscard]] int recovery_requests() const { return recovery_requests_; }
  [[nodiscard]] std::size_t pending() const { return inbox_.size(); }

 private:
  std::deque<hal::CanFrame> inbox_;
  std::vector<hal::CanFrame> sent_;
  std::vector<hal::CanFilter> filters_;
  hal::CanBusState state_ = hal::CanBusState::error_active;
  hal::CanErrorCounters errors_{};
  bool refuse_sends_ = false;
  int recovery_requests_ = 0;
};

// cycle_count() advances by cycles_per_read on every read, so a tick that
// reads it twice measures a chosen duration.
class FakeClock final : public hal::MonotonicClock {
 public:
  [[nodiscard]] std::uint64_t now_us() const override { return now_us_; }
  [[nodiscard]] std::uint32_t cycle_count() const override {
    cycles_ += cycles_per_read_;
    return cycles_;
  }
  void set_cycles_per_read(std::uint32_t cycles) { cycles_per_read_ = cycles; }
  void advance_us(std::uint64_t microseconds) { now_us_ += microseconds; }

 private:
  std::uint64_t now_us_ = 0;
  mutable std::uint32_t cycles_ = 0xFFFFFF00U;  // wraps early: differences must survive it
  std::uint32_t cycles_per_read_ = 0;
};

class FakeTick final : public hal::TickSource {
 public:
  void start(std::uint32_t period_us, hal::TickHandler& handler) override {
    period_us_ = period_us;
    handler_ = &handler;
  }
  void stop() override { handler_ = nullptr; }
  [[nodiscard]] std::uint32_t period_us() const override { return period_us_; }
  void fire() {
    if (handler_ != nullptr) {
      handler_->on_tick();
    }
  }
  [[nodiscard]] bool running() const { return handler_ != nullptr; }

 private:
  std::uint32_t period_us_ = 0;
  hal::TickHandler* handler_ = nullptr;
};

class FakeWatchdog final : public hal::Watchdog {
 public:
  void start(std::uint32_t timeout_ms) override { timeout_ms_ = timeout_ms; }
  void kick() override { ++kicks_; }
  [[nodiscard]] bool caused_last_reset() const override { return false; }
  [[nodiscard]] std::uint32_t timeout_ms() const { return timeout_ms_; }
  [[nodiscard]] int kicks() const { return kicks_; }

 private:
  std::uint32_t timeout_ms_ = 0;
  int kicks_ = 0;
};

// Two flash pages that behave like NOR flash: erase sets 0xFF, programming
// can only clear bits. A power cut after a budget of byte operations stops
// everything mid-way: an erase cut at byte k has erased bytes 0..k-1 only, a
// write cut at byte k has programmed bytes 0..k-1 only, and nothing works
// afterwards until power_on().
class FakeFlash final : public hal::FlashPages {
 public:
  explicit FakeFlash(std::size_t page_size = 256)
      : pages_{std::vector<std::uint8_t>(page_size, 0xFF), std::vector<std::uint8_t>(page_size, 0xFF)} {}

  [[nodiscard]] std::size_t page_size() const override { return pages_[0].size(); }
  bool erase(std::size_t page) override {
    if (page >= kPageCount) {
      return false;
    }
    ++erase_count_;
    for (auto& byte : pages_[page]) {
      if (!spend()) {
        return false;
      }
      byte = 0xFF;
    }
    return true;
  }
  bool write(std::size_t page, std::size_t offset, const std::uint8_t* bytes, std::size_t count) override {
    if (page >= kPageCount || offset + count > page_size()) {
      return false;
    }
    for (std::size_t i = 0; i < count; ++i) {
      if (!spend()) {
        return false;
      }
      if (offset + i != worn_offset_) {
        pages_[page][offset + i] = static_cast<std::uint8_t>(pages_[page][offset + i] & bytes[i]);
      }
    }
    return true;
  }
  bool read(std::size_t page, std::size_t offset, std::uint8_t* bytes, std::size_t count) const override {
    if (page >= kPageCount || offset + count > page_size() || powered_off_) {
      return false;
    }
    for (std::size_t i = 0; i < count; ++i) {
      bytes[i] = pages_[page][offset + i];
    }
    return true;
  }

  // Power fails after `operations` more byte erases/programs.
  void cut_power_after(std::size_t operations) {
    budget_ = operations;
    limited_ = true;
  }
  // The byte at `offset` of every page stays erased when programmed, and the
  // write still succeeds: a worn cell that only a read-back finds.
  void wear_out_byte(std::size_t offset) { worn_offset_ = offset; }
  void power_on() {
    powered_off_ = false;
    limited_ = false;
  }
  [[nodiscard]] std::size_t operations() const { return operations_; }
  [[nodiscard]] int erase_count() const { return erase_count_; }
  std::vector<std::uint8_t>& page(std::size_t index) { return pages_[index]; }

 private:
  bool spend() {
    if (powered_off_) {
      return false;
    }
    if (limited_) {
      if (budget_ == 0) {
        powered_off_ = true;
        return false;
      }
      --budget_;
    }
    ++operations_;
    return true;
  }

  std::array<std::vector<std::uint8_t>, kPageCount> pages_;
  std::size_t budget_ = 0;
  bool limited_ = false;
  bool powered_off_ = false;
  std::size_t operations_ = 0;
  int erase_count_ = 0;
  std::size_t worn_offset_ = static_cast<std::size_t>(-1);
};

class FakeDriverLines final : public hal::DriverLines {
 public:
  void set_enable(bool enabled) override { enabled_ = enabled; }
  [[nodiscard]] bool fault_asserted() const override { return fault_; }
  [[nodiscard]] bool enabled() const { return enabled_; }
  void assert_fault(bool fault) { fault_ = fault; }

 private:
  bool enabled_ = true;  // power-on state is not trusted: begin() must clear it
  bool fault_ = false;
};

class FakeConsole final : public hal::Console {
 public:
  void write(const char* text, std::size_t length) override { text_.append(text, length); }
  [[nodiscard]] const std::string& text() const { return text_; }

 private:
  std::string text_;
};

// Every fake of a board, and the hal::Board that refers to them.
struct FakeBoard {
  FakePwm pwm;
  FakeEncoders encoders;
  FakeAnalog analog;
  FakeCan can;
  FakeClock clock;
  FakeTick tick;
  FakeWatchdog watchdog;
  FakeFlash flash{2048};  // the G474's page: room for an uploaded gain set
  FakeDriverLines driver;
  FakeConsole console;

  hal::Board board() {
    return hal::Board{pwm, encoders, analog, can, clock, tick, watchdog, flash, driver, console};
  }
};

}  // namespace kiwi::fakes
