#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "kiwi/control/fixed_point_design.hpp"
#include "kiwi/model/constants.hpp"
#include "kiwi/model/kinematics.hpp"

namespace kiwi::control {

namespace {

constexpr double kUnlimited = 1e6;  // a shaping limit above this means "no shaping"

std::int8_t bits_for_range(double bound) {
  const double range = 4.0 * bound;
  const int integer_bits = static_cast<int>(std::ceil(std::log2(range)));
  const int bits = 31 - std::max(0, integer_bits);
  return static_cast<std::int8_t>(std::min(bits, 30));
}

// entry(r, c) = round(M(r, c)·2^(acc(r) − in(c))), shift(r) = acc(r) − out(r).
template <int R, int C>
fixed::FixedMatrix<R, C> quantise(const Eigen::Matrix<double, R, C>& m, const std::array<int, C>& in,
                                  const std::array<int, R>& out) {
  fixed::FixedMatrix<R, C> q;
  for (int r = 0; r < R; ++r) {
    int acc = out[static_cast<std::size_t>(r)] + 62;
    for (int c = 0; c < C; ++c) {
      const double v = std::fabs(m(r, c));
      if (v == 0.0) {
        continue;
      }
      int exponent = 0;
      std::frexp(v, &exponent);  // v < 2^exponent
      acc = std::min(acc, fixed::kEntryBits - exponent + in[static_cast<std::size_t>(c)]);
    }
    if (acc < out[static_cast<std::size_t>(r)]) {
      throw std::runtime_error("fixed point: gain row " + std::to_string(r) +
                               " too large for its output format");
    }
    q.shift[static_cast<std::size_t>(r)] = static_cast<std::int8_t>(acc - out[static_cast<std::size_t>(r)]);
    for (int c = 0; c < C; ++c) {
      const int exponent = acc - in[static_cast<std::size_t>(c)];
      q.entry[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)] =
          static_cast<std::int32_t>(std::llround(std::ldexp(m(r, c), exponent)));
    }
  }
  return q;
}

fixed::FixedScalar quantise_scalar(double value, int in, int out) {
  const auto q = quantise<1, 1>(Eigen::Matrix<double, 1, 1>(value), {in}, {out});
  return {q.entry[0][0], q.shift[0]};
}

template <int R, int C>
double relative_error(const Eigen::Matrix<double, R, C>& m, const fixed::FixedMatrix<R, C>& q,
                      const std::array<int, C>& in, const std::array<int, R>& out) {
  double worst = 0.0;
  for (int r = 0; r < R; ++r) {
    const double row_max = m.row(r).cwiseAbs().maxCoeff();
    if (row_max == 0.0) {
      continue;
    }
    const int acc = q.shift[static_cast<std::size_t>(r)] + out[static_cast<std::size_t>(r)];
    for (int c = 0; c < C; ++c) {
      const double back = std::ldexp(q.entry[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)],
                                     in[static_cast<std::size_t>(c)] - acc);
      worst = std::max(worst, std::fabs(back - m(r, c)) / row_max);
    }
  }
  return worst;
}

template <std::size_t N>
std::array<int, N> repeat(std::initializer_list<std::pair<int, int>> blocks) {
  std::array<int, N> out{};
  std::size_t at = 0;
  for (const auto& [count, bits] : blocks) {
    for (int k = 0; k < count; ++k) {
      out[at++] = bits;
    }
  }
  return out;
}

struct Layout {
  std::array<int, 9> model_in, feedback_in;
  std::array<int, 6> predict_out, innovation;
  std::array<int, 3> angle3, speed3, current3, voltage3, twist3, wheel_accel3;
  std::array<int, 9> observer_out;
  std::array<int, 8> current_ref_in;
  std::array<int, 6> ff_in;
};

Layout layout(const FixedFormat& f) {
  Layout l{};
  l.model_in = repeat<9>({{3, f.speed_bits}, {3, f.current_bits}, {3, f.voltage_bits}});
  l.feedback_in = repeat<9>({{3, f.speed_bits}, {3, f.current_bits}, {3, f.integrator_bits}});
  l.predict_out = repeat<6>({{3, f.speed_bits}, {3, f.current_bits}});
  l.innovation = repeat<6>({{3, f.angle_bits}, {3, f.current_bits}});
  l.angle3 = repeat<3>({{3, f.angle_bits}});
  l.speed3 = repeat<3>({{3, f.speed_bits}});
  l.current3 = repeat<3>({{3, f.current_bits}});
  l.voltage3 = repeat<3>({{3, f.voltage_bits}});
  l.twist3 = repeat<3>({{3, f.twist_bits}});
  l.wheel_accel3 = repeat<3>({{3, f.wheel_accel_bits}});
  l.observer_out = repeat<9>({{3, f.angle_bits}, {3, f.speed_bits}, {3, f.current_bits}});
  l.current_ref_in = repeat<8>({{3, f.speed_bits}, {3, f.wheel_accel_bits}, {2, f.force_bits}});
  l.ff_in = repeat<6>({{3, f.current_bits}, {3, f.speed_bits}});
  return l;
}

struct Matrices {
  Eigen::Matrix<double, 6, 9> predict;
  Eigen::Matrix<double, 3, 9> predict_angle;
  Eigen::Matrix3d weighted_inverse_kinematics;
  Eigen::Matrix<double, 3, 8> current_ref;
  Eigen::Matrix<double, 3, 6> voltage_ff;
};

Matrices matrices(const DriveGains<double>& g) {
  Matrices m;
  m.predict << g.dynamics, g.dynamics_from_voltage;
  m.predict_angle << g.angle_from_dynamics, g.angle_from_voltage;
  m.weighted_inverse_kinematics = g.wheel_speeds_from_twist;
  m.weighted_inverse_kinematics.col(2) /= g.pitch_radius_m;
  m.current_ref << Eigen::Matrix3d(g.current_per_wheel_speed.asDiagonal()), g.current_per_wheel_accel,
      g.current_per_body_force;
  m.voltage_ff << Eigen::Matrix3d(g.resistance_ohm.asDiagonal()),
      Eigen::Matrix3d(g.back_emf_v_per_rad_s.asDiagonal());
  return m;
}

}  // namespace

// The run-time conversions (fixed_point_adapter.hpp), in double.
std::int32_t to_fixed(double value, int bits) {
  return fixed::to_q(value, bits);
}
double from_fixed(std::int32_t raw, int bits) {
  return fixed::from_q<double>(raw, bits);
}

// The design model's values (R, limits, mass, pitch radius) come from the gains,
// so a gain set run on another plant keeps its own formats; p supplies only the
// hardware that identification takes unchanged from the base file (bus, wheel, encoder).
FixedFormat choose_fixed_format(const DriveGains<double>& g, const model::Parameters& p) {
  FixedFormat f;
  double no_load = 0.0;
  double stall = 0.0;
  for (std::size_t w = 0; w < 3; ++w) {
    no_load =
        std::max(no_load, p.electronics.bus_voltage_v / g.back_emf_v_per_rad_s(static_cast<Eigen::Index>(w)));
    stall = std::max(stall, p.electronics.bus_voltage_v / g.resistance_ohm(static_cast<Eigen::Index>(w)));
  }
  const double speed = std::max(g.wheel_speed_limit_rad_s, no_load);
  f.speed_bits = bits_for_range(speed);
  f.current_bits = bits_for_range(std::max(stall, g.current_limit_a));
  f.voltage_bits = bits_for_range(p.electronics.bus_voltage_v);
  f.angle_bits = bits_for_range(std::max(1.0, speed * g.ts_s));
  f.integrator_bits = bits_for_range(g.integrator_limit_rad);
  const double wheel_travel = speed * p.geometry.wheel_radius_m;
  const bool shaping = g.twist_accel_limit < kUnlimited && g.twist_jerk_limit < kUnlimited;
  double twist_bound = std::max(wheel_travel, wheel_travel / g.pitch_radius_m);  // ω command in rad/s
  if (shaping) {
    twist_bound = std::max({twist_bound, g.twist_accel_limit, g.twist_jerk_limit});
  }
  f.twist_bits = bits_for_range(twist_bound);
  const Eigen::Matrix3d k = matrices(g).weighted_inverse_kinematics;
  const double wheel_accel = shaping ? k.cwiseAbs().rowwise().sum().maxCoeff() * g.twist_accel_limit : 1.0;
  f.wheel_accel_bits = bits_for_range(wheel_accel);
  f.force_bits = bits_for_range(g.body_mass_kg * wheel_travel * wheel_travel / g.pitch_radius_m);
  return f;
}

FixedGains make_fixed_gains(const DriveGains<double>& g, const model::Parameters& p) {
  FixedGains out;
  out.format = choose_fixed_format(g, p);
  const FixedFormat& f = out.format;
  const Layout l = layout(f);
  const Matrices m = matrices(g);
  out.predict = quantise<6, 9>(m.predict, l.model_in, l.predict_out);
  out.predict_angle = quantise<3, 9>(m.predict_angle, l.model_in, l.angle3);
  out.observer_gain = quantise<9, 6>(g.observer_gain, l.innovation, l.observer_out);
  out.observer_gain_angles = quantise<9, 3>(g.observer_gain_angles, l.angle3, l.observer_out);
  out.feedback = quantise<3, 9>(g.feedback, l.feedback_in, l.voltage3);
  out.wheel_speeds_from_twist = quantise<3, 3>(m.weighted_inverse_kinematics, l.twist3, l.speed3);
  out.wheel_accels_from_twist = quantise<3, 3>(m.weighted_inverse_kinematics, l.twist3, l.wheel_accel3);
  out.current_ref = quantise<3, 8>(m.current_ref, l.current_ref_in, l.current3);
  out.voltage_ff = quantise<3, 6>(m.voltage_ff, l.ff_in, l.voltage3);
  Eigen::Matrix3d weighted_t = g.twist_from_wheel_speeds;
  weighted_t.row(2) *= g.pitch_radius_m;
  out.twist_from_wheel_speeds = quantise<3, 3>(weighted_t, l.speed3, l.twist3);
  out.back_emf = quantise<3, 3>(Eigen::Matrix3d(g.back_emf_v_per_rad_s.asDiagonal()), l.speed3, l.voltage3);
  for (int k = 0; k < 3; ++k) {
    out.drive_limit[static_cast<std::size_t>(k)] =
        to_fixed(g.resistance_ohm(k) * g.current_limit_a, f.voltage_bits);
  }
  out.integrator_step = quantise_scalar(g.ts_s, f.speed_bits, f.integrator_bits);
  out.integrator_from_angle = quantise_scalar(1.0, f.angle_bits, f.integrator_bits);
  out.twist_step = quantise_scalar(g.ts_s, f.twist_bits, f.twist_bits);
  out.weighted_from_rad_s = quantise_scalar(g.pitch_radius_m, f.twist_bits, f.twist_bits);
  out.force_from_twist_product =
      quantise_scalar(g.body_mass_kg / g.pitch_radius_m, f.twist_bits, f.force_bits);
  out.radians_per_count =
      quantise_scalar(2.0 * model::kPi / p.encoder_counts_per_wheel_rev(), 0, f.angle_bits);
  out.integrator_limit = to_fixed(g.integrator_limit_rad, f.integrator_bits);
  out.wheel_speed_limit = to_fixed(g.wheel_speed_limit_rad_s, f.speed_bits);
  out.shaping = g.twist_accel_limit < kUnlimited && g.twist_jerk_limit < kUnlimited;
  if (out.shaping) {
    out.accel_limit = to_fixed(g.twist_accel_limit, f.twist_bits);
    out.jerk_limit = to_fixed(g.twist_jerk_limit, f.twist_bits);
    out.jerk_per_tick = to_fixed(g.twist_jerk_limit * g.ts_s, f.twist_bits);
  }
  return out;
}

double worst_quantisation_error(const DriveGains<double>& g, const FixedGains& q) {
  const Layout l = layout(q.format);
  const Matrices m = matrices(g);
  return std::max(
      {relative_error<6, 9>(m.predict, q.predict, l.model_in, l.predict_out),
       relative_error<3, 9>(m.predict_angle, q.predict_angle, l.model_in, l.angle3),
       relative_error<9, 6>(g.observer_gain, q.observer_gain, l.innovation, l.observer_out),
       relative_error<9, 3>(g.observer_gain_angles, q.observer_gain_angles, l.angle3, l.observer_out),
       relative_error<3, 9>(g.feedback, q.feedback, l.feedback_in, l.voltage3),
       relative_error<3, 8>(m.current_ref, q.current_ref, l.current_ref_in, l.current3),
       relative_error<3, 6>(m.voltage_ff, q.voltage_ff, l.ff_in, l.voltage3)});
}

FixedControlInput to_fixed_input(const FixedFormat& f, const Eigen::Vector3d& angle_increment_rad,
                                 const Eigen::Vector3d& current_a, bool currents_valid,
                                 double bus_voltage_v) {
  return to_fixed_input(f,
                        ControlInput<double>{angle_increment_rad, current_a, currents_valid, bus_voltage_v});
}

FixedVector to_fixed_twist(const FixedFormat& f, const Eigen::Vector3d& twist) {
  return fixed::to_q(twist, f.twist_bits);
}

Eigen::Vector3d voltage_from_fixed(const FixedFormat& f, const FixedControlOutput& out) {
  return fixed::from_q<double>(out.voltage, f.voltage_bits);
}
Eigen::Vector3d speed_from_fixed(const FixedFormat& f, const FixedControlOutput& out) {
  return fixed::from_q<double>(out.estimated_wheel_speed, f.speed_bits);
}
Eigen::Vector3d current_from_fixed(const FixedFormat& f, const FixedControlOutput& out) {
  return fixed::from_q<double>(out.estimated_current, f.current_bits);
}

}  // namespace kiwi::control
