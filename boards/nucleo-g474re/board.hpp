// The Nucleo-G474RE drive board: STM32G474RE at 170 MHz with three PH/EN
// H-bridges (DRV8874-class: PH = direction, EN = PWM, shared nSLEEP, wired-OR
// nFAULT), three in-line current-sense amplifiers, three quadrature encoders
// and a CAN transceiver. Register-level drivers, no vendor HAL; registers in
// registers.hpp, pins in pin_map.hpp, numbers in board_config.hpp.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "double_word_writer.hpp"
#include "kiwi/hal/board.hpp"

namespace kiwi::board {

enum class ClockSource { hse_pll, hsi_pll };

// The bridges: TIM1 PWM plus direction lines (PwmOutput) and the shared sleep
// and fault lines (DriverLines). nSLEEP is high only when the driver is enabled
// and the mode is not coast; EN low with nSLEEP high brakes (low-side slow decay).
// nFAULT also drives TIM1's break input, which cuts the PWM in hardware.
class DriveStage final : public hal::PwmOutput, public hal::DriverLines {
 public:
  void init();
  void set_duties(const std::array<float, 3>& duty) override;
  void set_mode(hal::BridgeMode mode) override;
  [[nodiscard]] hal::BridgeMode mode() const override { return mode_; }
  void set_enable(bool enabled) override;
  [[nodiscard]] bool fault_asserted() const override;

 private:
  void apply_sleep_line();
  hal::BridgeMode mode_ = hal::BridgeMode::coast;
  bool enabled_ = false;
};

// The control tick: TIM1's update interrupt, once per PWM period (RCR = 1), at
// the counter's peak, half a period after the ADC sampled at the valley.
class PwmTick final : public hal::TickSource {
 public:
  void start(std::uint32_t period_us, hal::TickHandler& handler) override;
  void stop() override;
  [[nodiscard]] std::uint32_t period_us() const override { return period_us_; }
  void on_interrupt();

 private:
  hal::TickHandler* handler_ = nullptr;
  std::uint32_t period_us_ = 0;
};

class EncoderTimers final : public hal::QuadratureEncoders {
 public:
  void init();
  [[nodiscard]] std::array<std::uint16_t, 3> counts() const override;
};

// ADC1 injected sequence (three currents, bus voltage) triggered by TIM1 TRGO2.
class CurrentSense final : public hal::AnalogInputs {
 public:
  bool init();
  [[nodiscard]] hal::AnalogSample latest() const override;
};

class Fdcan1 final : public hal::CanBus {
 public:
  bool init(ClockSource clock);
  bool send(const hal::CanFrame& frame) override;
  bool receive(hal::CanFrame& frame) override;
  bool set_filters(const hal::CanFilter* filters, std::size_t count) override;
  [[nodiscard]] hal::CanBusState state() const override;
  [[nodiscard]] hal::CanErrorCounters error_counters() const override;
  void request_recovery() override;
};

class IndependentWatchdog final : public hal::Watchdog {
 public:
  void capture_reset_cause();
  void start(std::uint32_t timeout_ms) override;
  void kick() override;
  [[nodiscard]] bool caused_last_reset() const override { return caused_last_reset_; }

 private:
  bool caused_last_reset_ = false;
};

// The last two 2 KiB pages of flash bank 2. Flash programs 64-bit double
// words (ECC), once each: DoubleWordWriter turns byte writes into that (a write
// starts 8-byte aligned or continues the previous one).
class ParameterFlash final : public hal::FlashPages {
 public:
  [[nodiscard]] std::size_t page_size() const override;
  bool erase(std::size_t page) override;
  bool write(std::size_t page, std::size_t offset, const std::uint8_t* bytes, std::size_t count) override;
  bool read(std::size_t page, std::size_t offset, std::uint8_t* bytes, std::size_t count) const override;

 private:
  using Program = bool (*)(std::size_t page, std::size_t offset, const std::uint8_t* bytes);
  g474::DoubleWordWriter<Program> writer_{&program_double_word};
  static bool program_double_word(std::size_t page, std::size_t offset, const std::uint8_t* bytes);
};

// DWT cycle counter at 170 MHz, extended to 64 bits.
class CycleClock final : public hal::MonotonicClock {
 public:
  void init();
  [[nodiscard]] std::uint64_t now_us() const override;
  [[nodiscard]] std::uint32_t cycle_count() const override;

 private:
  mutable std::uint64_t cycles_high_ = 0;
  mutable std::uint32_t last_low_ = 0;
};

// LPUART1 at 115200 8N1 to the ST-LINK virtual COM port; blocking, main loop only.
class VcpConsole final : public hal::Console {
 public:
  void init();
  void write(const char* text, std::size_t length) override;
};

class StatusLed {
 public:
  void set(bool on);
};

struct InitReport {
  ClockSource clock = ClockSource::hsi_pll;
  bool adc_ready = false;  // regulator, calibration and ADRDY came up
  bool can_ready = false;  // FDCAN1 entered and left configuration mode
};

// Clocks, pins and every peripheral, bridges asleep (coast).
InitReport init();
ClockSource clock_source();
hal::Board& board();
DriveStage& drive_stage();
StatusLed& status_led();
VcpConsole& console();
CycleClock& clock();
// Bridges off, then waits for the watchdog (or a debugger).
[[noreturn]] void exit(int status);
// The NMI's work: returns only for a double ECC error in the parameter pages.
void on_nmi();

}  // namespace kiwi::board
