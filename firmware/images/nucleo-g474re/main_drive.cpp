// Nucleo-G474RE drive images: the drive application with the float MIMO
// controller (observer + LQR) on the board.
//
// Drive image: sensors and bridges are the board's peripherals. TIM1's update
// interrupt (20 kHz, the PWM period) runs the control tick and then the CAN
// poll, so the two never preempt each other (docs/firmware.md); the main loop
// integrates the odometry between interrupts and sleeps. Gains: ethon-realistic at 20 kHz.
//
// HIL image (KIWI_G474_HIL): the same application on the HIL board
// (boards/hil) over FDCAN1: sensors from HilSensor* frames, duties out as
// HilActuator, in lock-step with kiwi-plant: the main loop polls CAN and runs
// one tick per complete sensor sample and integrates the odometry, so the
// bridges stay in coast and no motor is needed. Gains:
// ethon-realistic at 1 kHz, kiwi-plant's default exchange rate.
//
// The robot and each image's configuration: configuration.hpp.
#include <array>

#include "board.hpp"
#include "board_config.hpp"
#include "kiwi/control/drive_controller.hpp"
#include "kiwi/firmware/drive_application.hpp"
#ifdef KIWI_G474_HIL
#include "kiwi/board/hil_board.hpp"
#endif
#include "nucleo-g474re/configuration.hpp"
#ifdef KIWI_G474_HIL
#include "kiwi/control/gains/ethon_realistic_1khz.hpp"
#else
#include "kiwi/control/gains/ethon_realistic_20khz.hpp"
#endif

namespace {

using Controller = kiwi::control::DriveController<float>;
using Application = kiwi::firmware::DriveApplication<Controller>;

#ifdef KIWI_G474_HIL
namespace gains = kiwi::control::gains::ethon_realistic_1khz;
constexpr std::uint32_t kTickPeriodUs = kiwi::images::nucleo_g474re::kHilTickPeriodUs;
#else
namespace gains = kiwi::control::gains::ethon_realistic_20khz;
constexpr std::uint32_t kTickPeriodUs = kiwi::board::g474::kPwmPeriodUs;

// The control tick, out of line: the board's linker script runs it from CCM
// SRAM by this name (the CAN poll after it stays in flash).
[[gnu::noinline]] void run_tick(Application& app) {
  app.on_tick();
}

// The tick handler the board's TIM1 interrupt calls.
class TickThenCan final : public kiwi::hal::TickHandler {
 public:
  explicit TickThenCan(Application& app) : app_(app) {}
  void on_tick() override {
    run_tick(app_);
    app_.poll_can();
  }

 private:
  Application& app_;
};
#endif
static_assert(gains::kControlPeriodS > kTickPeriodUs * 1e-6 - 1e-12 &&
                  gains::kControlPeriodS < kTickPeriodUs * 1e-6 + 1e-12,
              "the gain set is designed for this tick");

// The capture buffer in .bss, its size this board's (configuration.hpp).
std::array<kiwi::firmware::CaptureSample, kiwi::images::nucleo_g474re::kCaptureSamples> capture_storage;

}  // namespace

int main() {
  (void)kiwi::board::init();  // main never returns: the objects below live for ever
  const kiwi::hal::Board& board = kiwi::board::board();
  Controller controller(gains::float_gains());
#ifdef KIWI_G474_HIL
  // The HIL board over FDCAN1 in place of the peripherals; the board's own
  // bridges stay off.
  board.pwm.set_duties({});
  board.pwm.set_mode(kiwi::hal::BridgeMode::coast);
  board.driver.set_enable(false);
  kiwi::board::HilBoard hil(board.can);
  const kiwi::hal::Board over_can{hil,         hil, hil,          hil, board.clock, hil, board.watchdog,
                                  board.flash, hil, board.console};
  const kiwi::firmware::AppConfig config = kiwi::images::nucleo_g474re::hil_configuration();
  Application app(over_can, controller, config, &hil, capture_storage);
  app.start();  // the HIL board's tick: runs when the loop below calls it
  for (;;) {
    app.poll_can();
    while (hil.sample_pending()) {
      hil.on_tick();
      app.poll_can();
    }
    app.run_background();
  }
#else
  const kiwi::firmware::AppConfig config = kiwi::images::nucleo_g474re::drive_configuration();
  Application app(board, controller, config, nullptr, capture_storage);
  TickThenCan tick(app);
  app.begin();
  board.tick.start(config.tick_period_us, tick);
  for (;;) {
    app.run_background();  // the odometry: the main loop's, preempted by the tick
    asm volatile("wfi");
  }
#endif
}
