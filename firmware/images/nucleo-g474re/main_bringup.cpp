// Nucleo-G474RE bring-up image: brings the clock tree, bridges (asleep), ADC,
// encoders, FDCAN1 and the watchdog up, runs the 20 kHz tick from TIM1 and
// reports the sensors once a second on the ST-LINK virtual COM port
// (115200 8N1) and as a CAN frame, so the wiring can be checked before motors
// are driven. The bridges stay in coast throughout.
#include <atomic>
#include <cstdint>

#include "board.hpp"
#include "board_config.hpp"
#include "kiwi/firmware/text_buffer.hpp"

namespace {

using Line = kiwi::firmware::TextBuffer<200>;

void print(const Line& line) {
  kiwi::board::console().write(line.c_str(), line.size());
}

// Samples every sensor each tick and keeps the worst tick's length in cycles.
class BringUpTick final : public kiwi::hal::TickHandler {
 public:
  explicit BringUpTick(kiwi::hal::Board& board) : board_(board) {}

  void on_tick() override {
    const std::uint32_t start = board_.clock.cycle_count();
    encoders_ = board_.encoders.counts();
    analog_ = board_.analog.latest();
    fault_ = board_.driver.fault_asserted();
    const std::uint32_t cycles = board_.clock.cycle_count() - start;
    if (cycles > worst_cycles_) {
      worst_cycles_ = cycles;
    }
    ticks_.fetch_add(1, std::memory_order_relaxed);
  }

  [[nodiscard]] std::uint32_t ticks() const { return ticks_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::array<std::uint16_t, 3> encoders() const { return encoders_; }
  [[nodiscard]] kiwi::hal::AnalogSample analog() const { return analog_; }
  [[nodiscard]] bool fault() const { return fault_; }
  [[nodiscard]] std::uint32_t worst_cycles() const { return worst_cycles_; }

 private:
  kiwi::hal::Board& board_;
  std::atomic<std::uint32_t> ticks_{0};
  std::array<std::uint16_t, 3> encoders_{};
  kiwi::hal::AnalogSample analog_{};
  bool fault_ = false;
  std::uint32_t worst_cycles_ = 0;
};

constexpr std::uint16_t kStatusFrameId = 0x7F0;  // outside the protocol's identifier range

}  // namespace

int main() {
  const kiwi::board::InitReport report = kiwi::board::init();
  kiwi::hal::Board& board = kiwi::board::board();
  const bool watchdog_reset = board.watchdog.caused_last_reset();
  board.watchdog.start(100);

  Line line;
  line.text("kiwidrive bring-up on Nucleo-G474RE: 170 MHz from ")
      .text(report.clock == kiwi::board::ClockSource::hse_pll ? "24 MHz HSE" : "16 MHz HSI (no HSE)")
      .text(", ADC ")
      .text(report.adc_ready ? "ready" : "NOT ready")
      .text(", FDCAN1 ")
      .text(report.can_ready ? "ready" : "NOT ready")
      .text(watchdog_reset ? ", last reset by the WATCHDOG\n" : "\n");
  print(line);

  BringUpTick tick(board);
  board.pwm.set_mode(kiwi::hal::BridgeMode::coast);
  board.tick.start(kiwi::board::g474::kPwmPeriodUs, tick);

  std::uint32_t reported_ticks = 0;
  bool led = false;
  for (;;) {
    board.watchdog.kick();
    kiwi::hal::CanFrame received;
    while (board.can.receive(received)) {
      // Bring-up only listens: frames are counted by the controller, not acted on.
    }
    const std::uint32_t ticks = tick.ticks();
    if (ticks - reported_ticks < kiwi::board::g474::kPwmFrequencyHz / 2U) {
      continue;
    }
    reported_ticks = ticks;
    led = !led;
    kiwi::board::status_led().set(led);
    if (!led) {
      continue;
    }
    const auto encoders = tick.encoders();
    const auto analog = tick.analog();
    const auto can_errors = board.can.error_counters();
    line.clear();
    line.text("ticks ").unsigned_integer(ticks).text(" enc ");
    for (auto count : encoders) {
      line.unsigned_integer(count).text(" ");
    }
    line.text("I ");
    for (float current : analog.motor_current_a) {
      line.fixed(static_cast<double>(current), 3).text(" ");
    }
    line.text("A bus ").fixed(static_cast<double>(analog.bus_voltage_v), 2).text(" V fault ");
    line.text(tick.fault() ? "YES" : "no").text(" can tec/rec ").unsigned_integer(can_errors.transmit);
    line.text("/").unsigned_integer(can_errors.receive).text(" worst tick ");
    print(line.unsigned_integer(tick.worst_cycles()).text(" cycles\n"));

    if (board.can.state() == kiwi::hal::CanBusState::bus_off) {
      board.can.request_recovery();
    }
    kiwi::hal::CanFrame status;
    status.id = kStatusFrameId;
    status.length = 8;
    for (std::size_t wheel = 0; wheel < 3; ++wheel) {
      status.data[2 * wheel] = static_cast<std::uint8_t>(encoders[wheel] & 0xFFU);
      status.data[2 * wheel + 1] = static_cast<std::uint8_t>(encoders[wheel] >> 8U);
    }
    const auto bus_decivolts = static_cast<std::uint16_t>(analog.bus_voltage_v * 10.0F);
    status.data[6] = static_cast<std::uint8_t>(bus_decivolts & 0xFFU);
    status.data[7] = static_cast<std::uint8_t>(bus_decivolts >> 8U);
    (void)board.can.send(status);
  }
}
