#include <cmath>
#include <complex>
#include <limits>

#include "eigen_checks.hpp"
#include "kiwi/model/analysis.hpp"
#include "kiwi/model/builtin_parameters.hpp"
#include "kiwi/model/paper_checks.hpp"
#include "kiwi/model/parameter_file.hpp"

using kiwi::model::Complex;
using kiwi::model::DynamicSystem;
using kiwi::model::Excitation;
using kiwi::model::Stability;

namespace {

// G(s) = k / (τ s + 1) as x' = −x/τ + (k/τ) u, y = x.
DynamicSystem first_order_motor(double tau_s, double gain) {
  DynamicSystem sys;
  sys.a = Eigen::MatrixXd::Constant(1, 1, -1.0 / tau_s);
  sys.b = Eigen::MatrixXd::Constant(1, 1, gain / tau_s);
  sys.c = Eigen::MatrixXd::Identity(1, 1);
  sys.d = Eigen::MatrixXd::Zero(1, 1);
  return sys;
}

DynamicSystem ethon() {
  return kiwi::model::to_dynamic(
      kiwi::model::continuous_state_space<double>(kiwi::model::ethon_paper_parameters()));
}

DynamicSystem ethon_realistic() {
  return kiwi::model::to_dynamic(kiwi::model::continuous_state_space<double>(
      kiwi::model::load_parameters(std::string(KIWI_MODEL_PARAMS_DIR) + "/ethon-realistic.csv")));
}

}  // namespace

TEST_GROUP(Analysis){};

TEST(Analysis, FirstOrderMotorStepAndImpulseAreTheExponentials) {
  const double tau = 0.03;
  const double k = 2.0;
  const auto sys = first_order_motor(tau, k);
  const auto step = kiwi::model::time_response(sys, 0, Excitation::step, 0.1, 1e-3);
  const auto impulse = kiwi::model::time_response(sys, 0, Excitation::impulse, 0.1, 1e-3);
  LONGS_EQUAL(101, step.time_s.size());
  for (std::size_t i = 0; i < step.time_s.size(); ++i) {
    const double t = step.time_s[i];
    DOUBLES_EQUAL(k * (1.0 - std::exp(-t / tau)), step.outputs(static_cast<Eigen::Index>(i), 0), 1e-12);
    DOUBLES_EQUAL(k / tau * std::exp(-t / tau), impulse.outputs(static_cast<Eigen::Index>(i), 0), 1e-10);
  }
}

TEST(Analysis, FirstOrderMotorPolesGainTimeConstantAndBode) {
  const double tau = 0.03;
  const auto sys = first_order_motor(tau, 2.0);
  const auto poles = kiwi::model::poles(sys.a);
  DOUBLES_EQUAL(-1.0 / tau, poles[0].real(), 1e-12);
  DOUBLES_EQUAL(tau, kiwi::model::time_constants_s(sys.a)[0], 1e-15);
  CHECK(kiwi::model::stability(sys.a) == Stability::asymptotically_stable);
  DOUBLES_EQUAL(2.0, kiwi::model::dc_gain(sys)(0, 0), 1e-14);
  // At the corner frequency: |G| = k/√2, phase −45°.
  const auto bode = kiwi::model::frequency_response(sys, 0, 0, 1.0 / tau, 10.0 / tau, 2);
  DOUBLES_EQUAL(20.0 * std::log10(2.0 / std::sqrt(2.0)), bode.magnitude_db[0], 1e-12);
  DOUBLES_EQUAL(-45.0, bode.phase_deg[0], 1e-12);
  const auto tf = kiwi::model::transfer_function(sys, 0, 0);
  LONGS_EQUAL(1, tf.numerator.size());
  DOUBLES_EQUAL(2.0 / tau, tf.numerator[0], 1e-12);
  DOUBLES_EQUAL(1.0 / tau, tf.denominator[1], 1e-12);
}

TEST(Analysis, PureIntegratorIsMarginallyStableWithInfiniteDcGainAndRampStep) {
  DynamicSystem sys{Eigen::MatrixXd::Zero(1, 1), Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1),
                    Eigen::MatrixXd::Zero(1, 1)};
  CHECK(kiwi::model::stability(sys.a) == Stability::marginally_stable);
  LONGS_EQUAL(1, kiwi::model::integrator_count(sys.a));
  CHECK(kiwi::model::time_constants_s(sys.a).empty());
  CHECK(std::isinf(kiwi::model::dc_gain(sys)(0, 0)));
  const auto step = kiwi::model::time_response(sys, 0, Excitation::step, 1.0, 0.25);
  DOUBLES_EQUAL(0.75, step.outputs(3, 0), 1e-15);
  // −90° at every frequency.
  DOUBLES_EQUAL(-90.0, kiwi::model::frequency_response(sys, 0, 0, 0.5, 50.0, 3).phase_deg[2], 1e-12);
}

TEST(Analysis, DoubleIntegratorIsUnstableNotMarginal) {
  Eigen::MatrixXd a(2, 2);
  a << 0.0, 1.0, 0.0, 0.0;
  CHECK(kiwi::model::stability(a) == Stability::unstable);
  Eigen::MatrixXd growing = Eigen::MatrixXd::Constant(1, 1, 0.5);
  CHECK(kiwi::model::stability(growing) == Stability::unstable);
}

TEST(Analysis, StaircaseFindsTheUncontrollableMode) {
  // Two first-order lags, only the first driven: controllable dimension 1.
  Eigen::MatrixXd a(2, 2);
  a << -1.0, 0.0, 0.0, -2.0;
  Eigen::MatrixXd b(2, 1);
  b << 1.0, 0.0;
  LONGS_EQUAL(1, kiwi::model::controllability_staircase(a, b).controllable_dimension);
  CHECK_FALSE(kiwi::model::is_controllable(a, b));
  DOUBLES_EQUAL(0.0, kiwi::model::pbh_controllability_margin(a, b), 1e-15);
  b(1, 0) = 1.0;
  CHECK(kiwi::model::is_controllable(a, b));
  // Equal eigenvalues with one input can never be controllable (PBH).
  a(1, 1) = -1.0;
  CHECK_FALSE(kiwi::model::is_controllable(a, b));
}

TEST(Analysis, DrivetrainIsControllableAndObservableFromWhatTheFirmwareMeasures) {
  const auto plant = ethon();
  CHECK(kiwi::model::is_controllable(plant.a, plant.b));
  CHECK(kiwi::model::is_observable(plant.a, plant.c));
  CHECK(kiwi::model::is_observable(plant.a,
                                   kiwi::model::with_outputs(plant, kiwi::model::encoder_outputs()).c));
  CHECK(kiwi::model::is_observable(
      plant.a, kiwi::model::with_outputs(plant, kiwi::model::encoder_and_current_outputs()).c));
  CHECK(kiwi::model::pbh_controllability_margin(plant.a, plant.b) > 1e-9);
  // Wheel speeds alone cannot see the wheel angles (the integrators).
  const auto speeds = kiwi::model::with_outputs(plant, {3, 4, 5});
  LONGS_EQUAL(6, kiwi::model::controllability_staircase(plant.a.transpose(), speeds.c.transpose())
                     .controllable_dimension);
}

TEST(Analysis, DrivetrainIsMarginallyStableWithThreeIntegrators) {
  const auto plant = ethon();
  CHECK(kiwi::model::stability(plant.a) == Stability::marginally_stable);
  LONGS_EQUAL(3, kiwi::model::integrator_count(plant.a));
  LONGS_EQUAL(6, kiwi::model::time_constants_s(plant.a).size());
  // The angle outputs integrate the speeds: infinite DC gain on the diagonal.
  CHECK(std::isinf(kiwi::model::dc_gain(plant)(0, 0)));
}

TEST(Analysis, DcGainOfWheelSpeedIsTheHandDerivedMotorBalance) {
  // Steady state: k_t i = B_Σ q̇ and u = R i + (k_e/n1) q̇ ⇒ q̇/u = 1/(R B_Σ/k_t + k_e/n1).
  const auto p = kiwi::model::ethon_paper_parameters();
  const auto& m = p.motors[0];
  const double expected =
      1.0 / (m.resistance_ohm * m.resultant_damping_nm_s_per_rad / m.torque_constant_nm_per_a +
             m.speed_constant_v_s_per_rad / p.gear_ratio);
  DOUBLES_EQUAL(expected, kiwi::model::dc_gain(ethon())(3, 0), 1e-12);
  DOUBLES_EQUAL(0.0, kiwi::model::dc_gain(ethon())(4, 0), 1e-15);  // no steady cross effect
}

TEST(Analysis, ZeroPoleGainRebuildsTheFrequencyResponse) {
  const auto plant = ethon();
  for (const int output : {3, 4, 6, 9, 11}) {
    const auto zpk = kiwi::model::zero_pole_gain(plant, output, 0);
    const Complex s(0.0, 40.0);
    Complex value = zpk.gain;
    for (const auto& z : zpk.zeros) {
      value *= s - z;
    }
    for (const auto& p : zpk.poles) {
      value /= s - p;
    }
    const Complex direct = kiwi::model::frequency_response(plant, 40.0)(output, 0);
    CHECK_TEXT(std::abs(value - direct) <= 1e-6 * std::abs(direct), "zpk and G(jω) disagree");
  }
}

TEST(Analysis, TransferFunctionFromU2ToXiDotIsIdenticallyZero) {
  const auto tf = kiwi::model::transfer_function(ethon(), 9, 1);
  LONGS_EQUAL(1, tf.numerator.size());
  DOUBLES_EQUAL(0.0, tf.numerator[0], 0.0);
}

TEST(Analysis, PolynomialFromRootsExpandsConjugatePairs) {
  const auto poly = kiwi::model::polynomial_from_roots({Complex(-1, 2), Complex(-1, -2), Complex(3, 0)}, 2.0);
  // 2 (s² + 2s + 5)(s − 3) = 2s³ − 2s² − 2s − 30
  LONGS_EQUAL(4, poly.size());
  DOUBLES_EQUAL(2.0, poly[0], 1e-15);
  DOUBLES_EQUAL(-2.0, poly[1], 1e-14);
  DOUBLES_EQUAL(-2.0, poly[2], 1e-14);
  DOUBLES_EQUAL(-30.0, poly[3], 1e-13);
}

TEST(Analysis, WheelSpeedsFromVoltagesHaveOnlyTheAngleDecouplingZeros) {
  const auto zeros = kiwi::model::invariant_zeros(kiwi::model::with_outputs(ethon(), {3, 4, 5}));
  LONGS_EQUAL(3, zeros.size());
  for (const auto& z : zeros) {
    DOUBLES_EQUAL(0.0, std::abs(z), 1e-6);
  }
}

TEST_GROUP(PaperChecks){};

TEST(PaperChecks, TheFiveFactsOfSection31HoldForTheTableA1Parameters) {
  const auto checks = kiwi::model::evaluate_paper_checks(kiwi::model::ethon_paper_parameters());
  // 1. M2 has no effect on ξ̇ (exactly zero in T_robot and in the transfer function).
  DOUBLES_EQUAL(0.0, checks.t_robot_xi_from_wheel2, 0.0);
  CHECK(checks.xi_dot_from_u2_identically_zero);
  CHECK(checks.xi_dot_peak_from_u2_over_u1 < 1e-12);
  // 2. φ̇z equally from every block.
  CHECK(checks.omega_relative_spread < 1e-9);
  CHECK(checks.omega_final_from_u[0] != 0.0);
  // 3. Electrical L/R = 118 µs against a mechanical ~30 ms: two orders of magnitude and more.
  DOUBLES_EQUAL(0.000201 / 1.7, checks.electrical_time_constant_s, 1e-7);
  CHECK(checks.time_constant_ratio > 100.0 && checks.time_constant_ratio < 1000.0);
  // 4. Controllable and observable.
  CHECK(checks.controllable && checks.observable_full && checks.observable_encoders &&
        checks.observable_encoders_currents);
  // 5. Cross effect of the order of 10 % (8 % measured).
  CHECK(checks.cross_effect_impulse_peak_ratio > 0.05 && checks.cross_effect_impulse_peak_ratio < 0.15);
  DOUBLES_EQUAL(0.082, checks.cross_effect_acceleration_ratio, 0.001);
  // Table A1's consequence: 24 V turns a wheel at only ~0.3 rad/s with these values.
  DOUBLES_EQUAL(0.31, checks.wheel_speed_at_bus_voltage_rad_s, 0.01);
}

TEST(PaperChecks, RealisticDriveBlocksMakeTheBodyDominateAndCoupleTheWheels) {
  const auto p = kiwi::model::load_parameters(std::string(KIWI_MODEL_PARAMS_DIR) + "/ethon-realistic.csv");
  const auto checks = kiwi::model::evaluate_paper_checks(p);
  CHECK(checks.cross_effect_acceleration_ratio > 0.4);
  CHECK(checks.controllable && checks.observable_encoders);
  CHECK(checks.wheel_speed_at_bus_voltage_rad_s > 100.0);
  CHECK(ethon_realistic().a.allFinite());
}
