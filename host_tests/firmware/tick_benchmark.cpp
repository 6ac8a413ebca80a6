// Prints what one control tick of the application costs on this host, with
// the real DriveController<float> closing the loop around the simulated
// drivetrain: on_tick() (sensors, controller, safety, outputs, odometry) and
// poll_can() (a twist command every 20 ms, telemetry at the default rates)
// timed separately with steady_clock. Figures, not a test: run it from a
// host-release build.
//   firmware_tick_benchmark [ticks]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "fake_hal.hpp"
#include "kiwi/control/design.hpp"
#include "kiwi/control/drive_controller.hpp"
#include "kiwi/control/plant_simulator.hpp"
#include "kiwi/firmware/drive_application.hpp"
#include "kiwi/model/parameter_file.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double percentile_us(std::vector<double> samples_ns, double fraction) {
  std::sort(samples_ns.begin(), samples_ns.end());
  const auto index = static_cast<std::size_t>(fraction * static_cast<double>(samples_ns.size() - 1));
  return samples_ns[index] / 1000.0;
}

template <typename Message>
void deliver(kiwi::fakes::FakeCan& can, const Message& message) {
  kiwi::hal::CanFrame frame;
  kiwi::protocol::encode(message, 1, frame);
  can.deliver(frame);
}

}  // namespace

int main(int argc, char** argv) {
  const int ticks = argc > 1 ? std::atoi(argv[1]) : 20000;
  const auto parameters = kiwi::model::load_parameters(KIWI_PARAMS_DIR "/ethon-realistic.csv");
  const auto gains =
      kiwi::control::cast_gains<float>(kiwi::control::design_controller_gains(parameters, 0.001));
  kiwi::control::DriveController<float> controller(gains);
  kiwi::control::PlantSimulator<double> plant(parameters, 0.001);

  kiwi::fakes::FakeBoard fake;
  const kiwi::firmware::AppConfig config = kiwi::firmware::app_config_from(parameters, {1000, 1, 0});
  kiwi::firmware::DriveApplication<kiwi::control::DriveController<float>> app(fake.board(), controller,
                                                                              config);
  app.begin();
  for (const auto command :
       {kiwi::protocol::StateCommandCode::shutdown, kiwi::protocol::StateCommandCode::switch_on,
        kiwi::protocol::StateCommandCode::enable_operation}) {
    kiwi::protocol::StateCommand message;
    message.command = static_cast<std::uint8_t>(command);
    deliver(fake.can, message);
    app.poll_can();
  }

  std::vector<double> tick_ns;
  std::vector<double> poll_ns;
  tick_ns.reserve(static_cast<std::size_t>(ticks));
  poll_ns.reserve(static_cast<std::size_t>(ticks));
  std::uint8_t alive = 0;
  for (int i = 0; i < ticks; ++i) {
    if (i % 20 == 0) {
      kiwi::protocol::TwistCommand twist;
      twist.xi_dot_m_s = 0.4F;
      twist.omega_rad_s = (i / 2000) % 2 == 0 ? 0.5F : -0.5F;
      twist.alive_counter = alive++;
      deliver(fake.can, twist);
    }
    const auto t0 = Clock::now();
    app.on_tick();
    const auto t1 = Clock::now();
    app.poll_can();
    const auto t2 = Clock::now();
    app.run_background();  // the main loop's, timed by neither
    tick_ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    poll_ns.push_back(std::chrono::duration<double, std::nano>(t2 - t1).count());
    fake.can.sent().clear();
    const auto& duty = fake.pwm.duty();
    plant.set_duties(fake.pwm.mode() == kiwi::hal::BridgeMode::drive
                         ? Eigen::Vector3d(duty[0], duty[1], duty[2])
                         : Eigen::Vector3d::Zero());
    plant.advance();
    fake.encoders.counts_ref() = plant.encoder_counts();
    const Eigen::Vector3d current = plant.measured_currents_a();
    fake.analog.sample().motor_current_a = {static_cast<float>(current(0)), static_cast<float>(current(1)),
                                            static_cast<float>(current(2))};
    fake.analog.sample().bus_voltage_v = static_cast<float>(plant.bus_voltage_v());
  }
  std::printf(
      "firmware_tick_benchmark: %d ticks of DriveApplication<DriveController<float>> in closed loop\n",
      ticks);
  std::printf("  on_tick:  median %.2f us, p99 %.2f us, max %.2f us\n", percentile_us(tick_ns, 0.5),
              percentile_us(tick_ns, 0.99), percentile_us(tick_ns, 1.0));
  std::printf("  poll_can: median %.2f us, p99 %.2f us, max %.2f us\n", percentile_us(poll_ns, 0.5),
              percentile_us(poll_ns, 0.99), percentile_us(poll_ns, 1.0));
  std::printf("  state %d, faults 0x%04x, body twist %.3f m/s %.3f rad/s\n", static_cast<int>(app.state()),
              app.faults(), plant.body_twist()(0), plant.body_twist()(2));
  return app.faults() == 0 ? 0 : 1;
}
