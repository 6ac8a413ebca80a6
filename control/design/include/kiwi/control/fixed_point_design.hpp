// Host side of the fixed-point controller: choosing the Q formats from the
// parameter set and quantising the double-precision gains. The signal
// conversions below are the run-time ones (fixed_point_adapter.hpp) on Eigen
// vectors, for the tests that drive the integer controller directly.
#pragma once

#include <Eigen/Core>

#include "kiwi/control/drive_gains.hpp"
#include "kiwi/control/fixed_point_adapter.hpp"
#include "kiwi/control/fixed_point_controller.hpp"
#include "kiwi/model/parameters.hpp"

namespace kiwi::control {

// Formats: each signal's range is 4× its physical bound (speed limit or
// no-load speed, stall current, bus voltage, ...), rounded up to a power of two.
FixedFormat choose_fixed_format(const DriveGains<double>& g, const model::Parameters& p);
FixedGains make_fixed_gains(const DriveGains<double>& g, const model::Parameters& p);

// Largest relative error |quantised − exact| / max|row| over all fixed matrices.
double worst_quantisation_error(const DriveGains<double>& g, const FixedGains& f);

std::int32_t to_fixed(double value, int bits);
double from_fixed(std::int32_t raw, int bits);

FixedControlInput to_fixed_input(const FixedFormat& f, const Eigen::Vector3d& angle_increment_rad,
                                 const Eigen::Vector3d& current_a, bool currents_valid, double bus_voltage_v);
FixedVector to_fixed_twist(const FixedFormat& f, const Eigen::Vector3d& twist);
Eigen::Vector3d voltage_from_fixed(const FixedFormat& f, const FixedControlOutput& out);
Eigen::Vector3d speed_from_fixed(const FixedFormat& f, const FixedControlOutput& out);
Eigen::Vector3d current_from_fixed(const FixedFormat& f, const FixedControlOutput& out);

}  // namespace kiwi::control
