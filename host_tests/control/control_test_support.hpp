// Shared fixtures for the control tests: the realistic Ethon parameters from
// model/params, gain sets designed once per test program, and one input
// sequence for comparing controllers bit for bit.
#pragma once

#include "kiwi/control/design.hpp"
#include "kiwi/control/drive_controller.hpp"
#include "kiwi/control/plant_simulator.hpp"
#include "kiwi/control/scenario.hpp"
#include "kiwi/model/parameter_file.hpp"

namespace kiwi::test {

inline const model::Parameters& realistic_parameters() {
  static const model::Parameters p =
      model::load_parameters(std::string(KIWI_PARAMS_DIR) + "/ethon-realistic.csv");
  return p;
}

inline const control::ControllerGains<double>& realistic_gains_20khz() {
  static const control::ControllerGains<double> g =
      control::design_controller_gains(realistic_parameters(), 50e-6);
  return g;
}

inline control::Metrics run_closed_loop(const std::string& scenario_name, control::ControllerKind kind,
                                        control::ScalarKind scalar = control::ScalarKind::double_precision,
                                        void (*adjust)(control::Scenario&) = nullptr) {
  control::Scenario sc;
  control::make_named_scenario(scenario_name, realistic_parameters(), sc);
  if (adjust != nullptr) {
    adjust(sc);
  }
  control::RunOptions options;
  options.controller = kind;
  options.scalar = scalar;
  options.rate_hz = 20000.0;
  return control::run_scenario(realistic_parameters(), realistic_gains_20khz(), sc, options);
}

inline bool same_fixed_output(const kiwi::control::FixedControlOutput& a,
                              const kiwi::control::FixedControlOutput& b) {
  return a.voltage == b.voltage && a.estimated_wheel_speed == b.estimated_wheel_speed &&
         a.estimated_current == b.estimated_current && a.angle_innovation == b.angle_innovation &&
         a.voltage_saturated == b.voltage_saturated;
}

// Drives a double controller on the plant; every controller under test sees the same inputs.
// A saturating twist so the limiter and the frozen integrators are exercised too;
// every third tick without currents so both observer gains run.
template <typename Check>
void run_shared_inputs(Check&& check) {
  const auto& p = kiwi::test::realistic_parameters();
  const auto& g = kiwi::test::realistic_gains_20khz();
  kiwi::control::DriveController<double> driver(g.mimo);
  kiwi::control::PlantSimulator<double> plant(p, g.mimo.ts_s);
  driver.set_twist_command(Eigen::Vector3d(1.5, 0.0, 6.0));
  for (int k = 0; k < 4000; ++k) {
    const Eigen::Vector3d increment = plant.take_angle_increment_rad();
    const bool currents_valid = k % 3 != 0;
    const auto out =
        driver.step({increment, plant.measured_currents_a(), currents_valid, plant.bus_voltage_v()});
    check(increment, plant.measured_currents_a(), currents_valid, plant.bus_voltage_v());
    plant.set_voltages(out.voltage_v);
    plant.advance();
  }
}

}  // namespace kiwi::test
