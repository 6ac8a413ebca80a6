// The three H-bridges between the firmware's duties and the simulated motors:
// the one bridge model of kiwi-plant, kiwi-fw's in-process plant, the
// firmware tests' simulated robot and the emulated closed loop.
//
// Per motor, a bridge either conducts or is open. Conducting, it applies its
// duty of the bus voltage (duty 0: both low sides on, the motor shorted, i.e.
// brake). Open (all switches off: coast, the gate driver disabled, or a lead
// off), only the freewheel diodes conduct: a currentless motor whose back-EMF
// is below the bus voltage carries no current, modelled as the terminals
// sitting at the back-EMF; above the bus voltage, the diodes clamp the
// terminals to the bus and the motor feeds current back into it.
#pragma once

#include <array>
#include <cstddef>

#include "kiwi/control/plant_simulator.hpp"

namespace kiwi::control {

// Duties across the motors for the next period. The bridges hold them over
// the period, so an open bridge's terminals follow the back-EMF at the start.
template <typename Scalar>
void set_bridges(PlantSimulator<Scalar>& plant, const typename PlantSimulator<Scalar>::Vector& duty,
                 const std::array<bool, 3>& open) {
  typename PlantSimulator<Scalar>::Vector terminal = duty;
  for (std::size_t w = 0; w < 3; ++w) {
    if (open[w]) {
      const auto i = static_cast<Eigen::Index>(w);
      // set_duties clamps to [-1, 1]: the diodes' clamp at the bus voltage.
      terminal(i) = plant.back_emf_v_per_rad_s()(i) * plant.wheel_speed_rad_s()(i) / plant.bus_voltage_v();
    }
  }
  plant.set_duties(terminal);
}

}  // namespace kiwi::control
