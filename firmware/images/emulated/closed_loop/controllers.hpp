// The two controllers of the emulated closed-loop run, from the gain set the
// build designs from model/params/ethon-realistic.csv at 20 kHz
// (kiwi_control_gains, control/CMakeLists.txt), so they cannot go stale: the
// float MIMO DriveController for the Cortex-M4F, and the fixed-point one
// behind its float adapter for the M3.
#pragma once

#include "closed_loop/fixed_point_adapter.hpp"
#include "closed_loop/scenario.hpp"
#include "kiwi/control/drive_controller.hpp"
#include "kiwi/control/gains/ethon_realistic_20khz.hpp"

namespace kiwi::closed_loop {

static_assert(scenario_gains::kControlPeriodS > kTickPeriodUs * 1e-6 - 1e-12 &&
                  scenario_gains::kControlPeriodS < kTickPeriodUs * 1e-6 + 1e-12,
              "the gain set is designed for the scenario's tick");

inline control::DriveController<float> make_float_controller() {
  return control::DriveController<float>(scenario_gains::float_gains());
}

inline FixedPointFirmwareController make_fixed_controller() {
  return FixedPointFirmwareController();
}

}  // namespace kiwi::closed_loop
