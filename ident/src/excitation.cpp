#include "kiwi/ident/excitation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "kiwi/model/drivetrain.hpp"
#include "kiwi/model/kinematics.hpp"

namespace kiwi::ident {

namespace {
constexpr double kPi = 3.14159265358979323846;

// Feedback taps of maximum-length LFSRs (Xilinx XAPP052), orders 2..20.
constexpr std::array<std::array<int, 2>, 21> kTaps{
    {{0, 0},   {0, 0},   {2, 1},  {3, 2},  {4, 3},
     {5, 3},   {6, 5},   {7, 6},  {8, 6},   // order 8 needs 4 taps: 8,6,5,4
     {9, 5},   {10, 7},  {11, 9}, {12, 6},  // 12,6,4,1
     {13, 4},                               // 13,4,3,1
     {14, 5},                               // 14,5,3,1
     {15, 14}, {16, 15},                    // 16,15,13,4
     {17, 14}, {18, 11}, {19, 6},           // 19,6,2,1
     {20, 17}}};

std::uint32_t feedback(std::uint32_t state, int order) {
  const auto bit = [state](int tap) { return (state >> (tap - 1)) & 1u; };
  switch (order) {
    case 8:
      return bit(8) ^ bit(6) ^ bit(5) ^ bit(4);
    case 12:
      return bit(12) ^ bit(6) ^ bit(4) ^ bit(1);
    case 13:
      return bit(13) ^ bit(4) ^ bit(3) ^ bit(1);
    case 14:
      return bit(14) ^ bit(5) ^ bit(3) ^ bit(1);
    case 16:
      return bit(16) ^ bit(15) ^ bit(13) ^ bit(4);
    case 19:
      return bit(19) ^ bit(6) ^ bit(2) ^ bit(1);
    default:
      return bit(kTaps[static_cast<std::size_t>(order)][0]) ^ bit(kTaps[static_cast<std::size_t>(order)][1]);
  }
}
}  // namespace

std::vector<double> voltage_steps(const std::vector<double>& levels_v, std::size_t hold_ticks) {
  std::vector<double> out;
  out.reserve(levels_v.size() * hold_ticks);
  for (double level : levels_v) {
    out.insert(out.end(), hold_ticks, level);
  }
  return out;
}

std::vector<double> prbs(int order, double amplitude_v, std::size_t ticks_per_bit, std::size_t length,
                         std::uint32_t seed) {
  if (order < 2 || order > 20) {
    throw std::invalid_argument("PRBS order must be 2..20");
  }
  if (ticks_per_bit == 0) {
    throw std::invalid_argument("PRBS ticks_per_bit must be at least 1");
  }
  const std::uint32_t mask = (1u << order) - 1u;
  std::uint32_t state = seed & mask;
  if (state == 0) {
    state = 1;  // the all-zero state never leaves itself
  }
  std::vector<double> out;
  out.reserve(length);
  while (out.size() < length) {
    const double value = (state & 1u) != 0 ? amplitude_v : -amplitude_v;
    for (std::size_t t = 0; t < ticks_per_bit && out.size() < length; ++t) {
      out.push_back(value);
    }
    state = ((state << 1) | feedback(state, order)) & mask;
  }
  return out;
}

std::vector<double> chirp(double amplitude_v, double f0_hz, double f1_hz, double period_s,
                          std::size_t length) {
  std::vector<double> out(length);
  const double duration_s = period_s * static_cast<double>(length);
  for (std::size_t k = 0; k < length; ++k) {
    const double t = period_s * static_cast<double>(k);
    out[k] = amplitude_v * std::sin(2.0 * kPi * (f0_hz * t + 0.5 * (f1_hz - f0_hz) * t * t / duration_s));
  }
  return out;
}

PoseExtent pose_extent(const std::vector<Eigen::Vector3d>& twists, double period_s) {
  PoseExtent extent;
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();
  for (const auto& twist : twists) {
    const double heading = pose(2) + 0.5 * twist(2) * period_s;  // mid-period heading
    pose(0) += (std::cos(heading) * twist(0) - std::sin(heading) * twist(1)) * period_s;
    pose(1) += (std::sin(heading) * twist(0) + std::cos(heading) * twist(1)) * period_s;
    pose(2) += twist(2) * period_s;
    extent.max_distance_m = std::max(extent.max_distance_m, std::hypot(pose(0), pose(1)));
    extent.max_heading_rad = std::max(extent.max_heading_rad, std::fabs(pose(2)));
  }
  extent.final_pose = pose;
  return extent;
}

std::vector<Eigen::Vector3d> zero_mean_motion(const std::vector<Eigen::Vector3d>& directions,
                                              double segment_s, double rest_s, double period_s,
                                              const MotionLimits& limits, double margin) {
  const auto bump_ticks = static_cast<std::size_t>(std::lround(segment_s / period_s));
  const auto rest_ticks = static_cast<std::size_t>(std::lround(rest_s / period_s));
  std::vector<Eigen::Vector3d> out;
  for (const auto& direction : directions) {
    std::vector<Eigen::Vector3d> segment;
    for (std::size_t k = 0; k < bump_ticks; ++k) {
      const double s = std::sin(kPi * (static_cast<double>(k) + 0.5) / static_cast<double>(bump_ticks));
      segment.emplace_back(direction * s * s);
    }
    for (std::size_t k = 0; k < bump_ticks; ++k) {
      segment.push_back(-segment[bump_ticks - 1 - k]);  // retrace: time-reversed and negated
    }
    // Scale down until the binding coordinate sits at margin × its limit; the
    // extent of a turning path is not linear in the scale, so iterate.
    double scale = 1.0;
    for (int iteration = 0; iteration < 30; ++iteration) {
      std::vector<Eigen::Vector3d> scaled(segment);
      for (auto& t : scaled) {
        t *= scale;
      }
      const PoseExtent e = pose_extent(scaled, period_s);
      const double usage = std::max(e.max_distance_m / (margin * limits.max_distance_m),
                                    e.max_heading_rad / (margin * limits.max_heading_rad));
      if (!(usage > 0.0) || std::fabs(usage - 1.0) < 1e-6) {
        break;
      }
      scale /= usage;
    }
    for (const auto& t : segment) {
      out.emplace_back(t * scale);
    }
    out.insert(out.end(), rest_ticks, Eigen::Vector3d::Zero());
  }
  return out;
}

std::vector<std::array<double, 3>> feedforward_voltages(const model::Parameters& nominal,
                                                        double coulomb_wheel_nm,
                                                        const std::vector<Eigen::Vector3d>& twists,
                                                        double period_s, double max_voltage_v) {
  const Eigen::Matrix3d j_inv = model::wheel_speeds_from_twist_matrix<double>(nominal.geometry);
  const Eigen::Matrix3d t_robot = model::robot_twist_from_wheels_matrix<double>(nominal.geometry);
  const Eigen::Matrix3d inertia = model::drive_inertia_matrix(nominal);
  const double n1 = nominal.gear_ratio;
  const std::size_t n = twists.size();
  std::vector<std::array<double, 3>> out(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d& twist = twists[k];
    const Eigen::Vector3d speed = j_inv * twist;
    const Eigen::Vector3d next = j_inv * (k + 1 < n ? twists[k + 1] : twists[k]);
    const Eigen::Vector3d previous = j_inv * (k > 0 ? twists[k - 1] : twists[k]);
    const Eigen::Vector3d acceleration = (next - previous) / (2.0 * period_s);
    const Eigen::Vector2d force(-nominal.body.mass_kg * twist(2) * twist(1),
                                nominal.body.mass_kg * twist(2) * twist(0));
    Eigen::Vector3d load = t_robot.transpose().leftCols<2>() * force;
    for (int w = 0; w < 3; ++w) {
      load(w) += coulomb_wheel_nm * speed(w) / (std::fabs(speed(w)) + 0.5);  // smoothed: no voltage jumps
    }
    Eigen::Vector3d torque = inertia * acceleration + n1 * load;
    for (std::size_t w = 0; w < 3; ++w) {
      const auto& motor = nominal.motors[w];
      const auto i = static_cast<Eigen::Index>(w);
      torque(i) += motor.resultant_damping_nm_s_per_rad * speed(i);
      const double current = torque(i) / motor.torque_constant_nm_per_a;
      const double voltage =
          motor.resistance_ohm * current + motor.speed_constant_v_s_per_rad / n1 * speed(i);
      out[k][w] = std::clamp(voltage, -max_voltage_v, max_voltage_v);
    }
  }
  return out;
}

std::vector<WheelReference> wheel_references(const model::Parameters& nominal,
                                             const std::vector<Eigen::Vector3d>& twists, double period_s) {
  const Eigen::Matrix3d j_inv = model::wheel_speeds_from_twist_matrix<double>(nominal.geometry);
  std::vector<WheelReference> out(twists.size());
  std::array<double, 3> angle{};
  for (std::size_t k = 0; k < twists.size(); ++k) {
    const Eigen::Vector3d speed = j_inv * twists[k];
    for (std::size_t w = 0; w < 3; ++w) {
      out[k].angle_rad[w] = angle[w];  // at the start of tick k
      out[k].speed_rad_s[w] = speed(static_cast<Eigen::Index>(w));
      angle[w] += speed(static_cast<Eigen::Index>(w)) * period_s;
    }
  }
  return out;
}

std::array<double, 3> tracking_voltage(const std::array<double, 3>& feedforward_v,
                                       const WheelReference& reference,
                                       const std::array<double, 3>& angle_rad,
                                       const std::array<double, 3>& speed_rad_s, const TrackingGains& gains,
                                       double max_voltage_v) {
  std::array<double, 3> out{};
  for (std::size_t w = 0; w < 3; ++w) {
    const double v = feedforward_v[w] + gains.angle_v_per_rad * (reference.angle_rad[w] - angle_rad[w]) +
                     gains.speed_v_s_per_rad * (reference.speed_rad_s[w] - speed_rad_s[w]);
    out[w] = std::clamp(v, -max_voltage_v, max_voltage_v);
  }
  return out;
}

}  // namespace kiwi::ident
