// Nucleo-G474RE drive images: the drive application with the float MIMO
// controller (observer + LQR) on the board.
//
// Drive image: sensors and bridges are the board's peripherals. TIM1's update
// interrupt (20 kHz, the PWM period) runs the control tick and then the CAN
// poll, so the two never preempt each other (docs/firmware.md); the main loop
// only sleeps. Gains: ethon-realistic at 20 kHz.
//
// HIL image (KIWI_G474_HIL): the same application takes its sensors from CAN
// (HilSensor* frames) and sends its duties there (HilActuator), in lock-step
// with kiwi-plant: the main loop polls CAN and runs one tick per complete
// sensor sample, so the bridges stay in coast and no motor is needed. Gains:
// ethon-realistic at 1 kHz, kiwi-plant's default exchange rate.
//
// The gains are build-time designs for model/params/ethon-realistic.csv
// (control/CMakeLists.txt) until a parameter file for the real robot exists.
#include "board.hpp"
#include "board_config.hpp"
#include "kiwi/control/drive_controller.hpp"
#include "kiwi/firmware/drive_application.hpp"
#include "kiwi/model/builtin_parameters.hpp"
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
constexpr std::uint32_t kTickPeriodUs = 1000;
#else
namespace gains = kiwi::control::gains::ethon_realistic_20khz;
constexpr std::uint32_t kTickPeriodUs = kiwi::board::g474::kPwmPeriodUs;

// The tick handler the board's TIM1 interrupt calls.
class TickThenCan final : public kiwi::hal::TickHandler {
 public:
  explicit TickThenCan(Application& app) : app_(app) {}
  void on_tick() override {
    app_.on_tick();
    app_.poll_can();
  }

 private:
  Application& app_;
};
#endif
static_assert(gains::kControlPeriodS > kTickPeriodUs * 1e-6 - 1e-12 &&
                  gains::kControlPeriodS < kTickPeriodUs * 1e-6 + 1e-12,
              "the gain set is designed for this tick");

}  // namespace

int main() {
  (void)kiwi::board::init();  // main never returns: the objects below live for ever
  const kiwi::hal::Board& board = kiwi::board::board();
  const auto parameters = kiwi::model::ethon_realistic_parameters();

  Controller controller(gains::float_gains());
  kiwi::firmware::AppConfig config;
  config.geometry = parameters.geometry;
  config.encoder_counts_per_wheel_rev = static_cast<float>(parameters.encoder_counts_per_wheel_rev());
  config.tick_period_us = kTickPeriodUs;
  config.cycles_per_us = kiwi::board::g474::kSysclkHz / 1'000'000U;
#ifdef KIWI_G474_HIL
  config.hil_mode = true;
  config.watchdog_timeout_ms = 0;  // lock-step waits for the plant as long as it takes
  Application app(board, controller, config);
  app.begin();
  for (;;) {
    app.poll_can();
    while (app.hil_sample_pending()) {
      app.on_tick();
      app.poll_can();
    }
  }
#else
  config.watchdog_timeout_ms = 20;  // kicked every tick
  Application app(board, controller, config);
  TickThenCan tick(app);
  app.begin();
  board.tick.start(config.tick_period_us, tick);
  for (;;) {
    asm volatile("wfi");
  }
#endif
}
