#include <cmath>
#include <cstdint>

#include "control_test_support.hpp"
#include "eigen_checks.hpp"
#include "kiwi/control/plant_simulator.hpp"
#include "kiwi/model/discrete_drivetrain.hpp"

using kiwi::control::PlantEffects;
using kiwi::control::PlantSimulator;
using Vector3 = Eigen::Vector3d;

namespace {

PlantEffects ideal() {
  PlantEffects e;
  e.encoder_quantisation = false;
  return e;
}

}  // namespace

TEST_GROUP(PlantSimulator){};

TEST(PlantSimulator, LockedRotorCurrentIsFirstOrder) {
  auto p = kiwi::test::realistic_parameters();
  for (auto& m : p.motors) {
    m.resultant_inertia_kg_m2 = 1e9;  // the wheels cannot turn
  }
  PlantSimulator<double> plant(p, 50e-6, ideal());
  plant.set_voltages(Vector3(12.0, -6.0, 3.0));
  const double tau = p.motors[0].inductance_h / p.motors[0].resistance_ohm;
  for (int k = 1; k <= 20; ++k) {
    plant.advance();
    const double t = 50e-6 * k;
    const Vector3 expected =
        Vector3(12.0, -6.0, 3.0) / p.motors[0].resistance_ohm * (1.0 - std::exp(-t / tau));
    CHECK_MATRIX_NEAR(expected, plant.current_a(), 1e-5 * 12.0 / p.motors[0].resistance_ohm);
  }
}

TEST(PlantSimulator, EqualVoltagesSettleAtTheClosedFormSpeed) {
  const auto& p = kiwi::test::realistic_parameters();
  PlantSimulator<double> plant(p, 1e-3, ideal());
  plant.set_voltages(Vector3::Constant(6.0));
  for (int k = 0; k < 30000; ++k) {
    plant.advance();
  }
  // Steady state per wheel: k_t i = B ω and u = R i + (k_e/n1) ω.
  const auto& m = p.motors[0];
  const double speed =
      6.0 / (m.resistance_ohm * m.resultant_damping_nm_s_per_rad / m.torque_constant_nm_per_a +
             m.speed_constant_v_s_per_rad / p.gear_ratio);
  CHECK_MATRIX_NEAR(Vector3::Constant(speed), plant.wheel_speed_rad_s(), 1e-4 * speed);
  // Equal wheel speeds are a pure rotation.
  DOUBLES_EQUAL(0.0, plant.body_twist().head<2>().norm(), 1e-9);
}

TEST(PlantSimulator, OneTickMatchesTheZohModel) {
  const auto& p = kiwi::test::realistic_parameters();
  PlantSimulator<double> plant(p, 50e-6, ideal());
  const auto zoh = kiwi::model::discretize_drivetrain(p, 50e-6);
  Eigen::Matrix<double, 9, 1> x = Eigen::Matrix<double, 9, 1>::Zero();
  const Vector3 u(10.0, -4.0, 7.0);
  plant.set_voltages(u);
  Vector3 angle = Vector3::Zero();
  for (int k = 0; k < 200; ++k) {
    x = zoh.ad * x + zoh.bd * u;
    plant.advance();
    angle += plant.take_angle_increment_rad();
  }
  CHECK_MATRIX_NEAR(x.segment<3>(3), plant.wheel_speed_rad_s(), 1e-6 * x.segment<3>(3).norm());
  CHECK_MATRIX_NEAR(x.tail<3>(), plant.current_a(), 1e-6 * x.tail<3>().norm());
  CHECK_MATRIX_NEAR(x.head<3>(), angle, 1e-6 * x.head<3>().norm());
}

TEST(PlantSimulator, EncoderCountsWrapAndDifferencesStayExact) {
  const auto& p = kiwi::test::realistic_parameters();
  PlantSimulator<double> plant(p, 1e-3);
  plant.set_voltages(Vector3(20.0, -20.0, 0.0));
  auto previous = plant.encoder_counts();
  std::int64_t travelled = 0;
  bool wrapped = false;
  for (int k = 0; k < 3000; ++k) {
    plant.advance();
    const auto now = plant.encoder_counts();
    // What the firmware does: a 16-bit difference, exact while |Δ| < 32768 per tick.
    const auto delta = static_cast<std::int16_t>(static_cast<std::uint16_t>(now[0] - previous[0]));
    wrapped = wrapped || now[0] < previous[0];
    travelled += delta;
    previous = now;
  }
  CHECK_TRUE(wrapped);
  const double counts_per_rad = p.encoder_counts_per_wheel_rev() / (2.0 * 3.14159265358979323846);
  CHECK(std::fabs(static_cast<double>(travelled) - plant.wheel_angle_rad()(0) * counts_per_rad) < 1.0);
}

// The identification fits Coulomb + viscous friction; the plant's smoothing
// must leave exactly that a little above rest, at 1 rad/s (13 widths).
TEST(PlantSimulator, FrictionIsCoulombPlusViscousAboveItsSmoothingWidth) {
  const auto& p = kiwi::test::realistic_parameters();
  PlantEffects e = ideal();
  e.friction = true;
  const auto& m = p.motors[0];
  const double speed_rad_s = 1.0;
  const double torque_nm = m.resultant_damping_nm_s_per_rad * speed_rad_s +
                           p.gear_ratio * (e.coulomb_torque_nm + e.viscous_torque_nm_s_per_rad * speed_rad_s);
  const double voltage_v = m.resistance_ohm * torque_nm / m.torque_constant_nm_per_a +
                           m.speed_constant_v_s_per_rad / p.gear_ratio * speed_rad_s;
  PlantSimulator<double> plant(p, 1e-3, e);
  plant.set_voltages(Vector3::Constant(voltage_v));
  for (int k = 0; k < 30000; ++k) {
    plant.advance();
  }
  CHECK_MATRIX_NEAR(Vector3::Constant(speed_rad_s), plant.wheel_speed_rad_s(), 1e-4 * speed_rad_s);
}

TEST(PlantSimulator, RotatingFrameTermTurnsTheVelocityWithTheBody) {
  const auto& p = kiwi::test::realistic_parameters();
  PlantEffects with = ideal();
  with.rotating_frame = true;
  PlantSimulator<double> linear(p, 1e-3, ideal());
  PlantSimulator<double> rotating(p, 1e-3, with);
  // Voltages for forward motion while turning left.
  const Eigen::Matrix3d j_inv = kiwi::model::wheel_speeds_from_twist_matrix<double>(p.geometry);
  const Vector3 u = 0.173 * j_inv * Vector3(0.5, 0.0, 2.0);
  linear.set_voltages(u);
  rotating.set_voltages(u);
  for (int k = 0; k < 500; ++k) {
    linear.advance();
    rotating.advance();
  }
  // Without the centripetal force supplied, the body drifts outwards (−η when turning left).
  DOUBLES_EQUAL(0.0, linear.body_twist()(1), 1e-9);
  CHECK(rotating.body_twist()(1) < -1e-3);
}

TEST(PlantSimulator, CurrentNoiseHasTheParameterFileSigma) {
  const auto& p = kiwi::test::realistic_parameters();
  PlantEffects e = ideal();
  e.current_noise = true;
  PlantSimulator<double> plant(p, 50e-6, e);
  double sum_sq = 0.0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    plant.advance();
    sum_sq += (plant.measured_currents_a() - plant.current_a()).squaredNorm();
  }
  DOUBLES_EQUAL(p.electronics.current_noise_a, std::sqrt(sum_sq / (3.0 * n)),
                0.03 * p.electronics.current_noise_a);
}
