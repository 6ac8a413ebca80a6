// Excitation sequences as pure functions of their settings, one value per
// tick. The electrical part uses voltage steps, PRBS and chirps; the
// mechanical part zero-mean body motions that come back to their start, turned
// into motor voltages by the nominal model's feedforward.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "kiwi/model/parameters.hpp"

namespace kiwi::ident {

// Each level held for hold_ticks ticks, in order.
std::vector<double> voltage_steps(const std::vector<double>& levels_v, std::size_t hold_ticks);

// Maximum-length PRBS of a Fibonacci LFSR of `order` bits (2..20), period
// 2^order - 1 bits, ±amplitude_v, each bit held ticks_per_bit ticks.
std::vector<double> prbs(int order, double amplitude_v, std::size_t ticks_per_bit, std::size_t length,
                         std::uint32_t seed);

// Linear chirp amplitude·sin(2π(f0 t + (f1-f0) t²/(2T))) over length ticks.
std::vector<double> chirp(double amplitude_v, double f0_hz, double f1_hz, double period_s,
                          std::size_t length);

struct MotionLimits {
  double max_distance_m = 0.5;   // from the start, at any time
  double max_heading_rad = 1.0;  // from the start heading, at any time
};

struct PoseExtent {
  double max_distance_m = 0.0;
  double max_heading_rad = 0.0;
  Eigen::Vector3d final_pose = Eigen::Vector3d::Zero();  // x, y, heading
};

// Where a body-twist sequence (F4, one per tick) takes the robot.
PoseExtent pose_extent(const std::vector<Eigen::Vector3d>& twists, double period_s);

// For each direction (a body twist, F4), a raised-cosine bump of
// segment_s seconds and its time-reversed negation, which retraces the path
// back to the start; rest_s at rest between segments. Each segment is scaled
// so its extent is `margin` times the limits in the binding coordinate.
std::vector<Eigen::Vector3d> zero_mean_motion(const std::vector<Eigen::Vector3d>& directions,
                                              double segment_s, double rest_s, double period_s,
                                              const MotionLimits& limits, double margin);

// Motor voltages that make the nominal model follow the twists:
// u = R i + (k_e/n1) q̇ with k_t i = (Θ_Σ + n1 M) q̈ + B_Σ q̇ + n1 (Coulomb + rotating-frame load),
// clipped to ±max_voltage_v.
std::vector<std::array<double, 3>> feedforward_voltages(const model::Parameters& nominal,
                                                        double coulomb_wheel_nm,
                                                        const std::vector<Eigen::Vector3d>& twists,
                                                        double period_s, double max_voltage_v);

// Wheel angles and speeds the twists mean, the references a runner tracks.
struct WheelReference {
  std::array<double, 3> angle_rad{};
  std::array<double, 3> speed_rad_s{};
};
std::vector<WheelReference> wheel_references(const model::Parameters& nominal,
                                             const std::vector<Eigen::Vector3d>& twists, double period_s);

// The runner's law: feedforward plus a PD correction on each wheel's angle, so
// the robot follows the planned path, and comes back to its start, whatever
// the true parameters. Clipped to ±max_voltage_v.
struct TrackingGains {
  double angle_v_per_rad = 8.0;
  double speed_v_s_per_rad = 0.3;
};
std::array<double, 3> tracking_voltage(const std::array<double, 3>& feedforward_v,
                                       const WheelReference& reference,
                                       const std::array<double, 3>& angle_rad,
                                       const std::array<double, 3>& speed_rad_s, const TrackingGains& gains,
                                       double max_voltage_v);

}  // namespace kiwi::ident
