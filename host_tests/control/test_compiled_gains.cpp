// The gain headers generated at build time (control/CMakeLists.txt) against a
// fresh design from the same parameter file, and the integer controller with
// a set built in against the same set copied at run time.
#include "control_test_support.hpp"
#include "eigen_checks.hpp"
#include "kiwi/control/fixed_point_design.hpp"
#include "kiwi/control/gains/ethon_realistic_1khz.hpp"
#include "kiwi/control/gains/ethon_realistic_20khz.hpp"

namespace gains = kiwi::control::gains;

TEST_GROUP(CompiledGains){};

TEST(CompiledGains, FloatSetEqualsAFreshDesign) {
  const auto compiled = gains::ethon_realistic_20khz::float_gains();
  const auto& fresh = kiwi::test::realistic_gains_20khz();
  DOUBLES_EQUAL(50e-6, gains::ethon_realistic_20khz::kControlPeriodS, 1e-15);
  CHECK_MATRIX_NEAR(fresh.mimo.feedback.cast<float>(), compiled.mimo.feedback,
                    1e-6F * fresh.mimo.feedback.cwiseAbs().maxCoeff());
  CHECK_MATRIX_NEAR(fresh.mimo.observer_gain.cast<float>(), compiled.mimo.observer_gain, 1e-6F);
}

TEST(CompiledGains, FixedSetEqualsAFreshQuantisation) {
  const auto fresh = kiwi::control::make_fixed_gains(kiwi::test::realistic_gains_20khz().mimo,
                                                     kiwi::test::realistic_parameters());
  constexpr const auto& compiled = gains::ethon_realistic_20khz::kFixed;
  CHECK(fresh.feedback.entry == compiled.feedback.entry);
  CHECK(fresh.feedback.shift == compiled.feedback.shift);
  CHECK(fresh.observer_gain.entry == compiled.observer_gain.entry);
  CHECK(fresh.predict.entry == compiled.predict.entry);
  LONGS_EQUAL(fresh.format.speed_bits, compiled.format.speed_bits);
}

TEST(CompiledGains, HilRateSetIsForOneKilohertz) {
  DOUBLES_EQUAL(1e-3, gains::ethon_realistic_1khz::kControlPeriodS, 1e-15);
  const auto g = gains::ethon_realistic_1khz::float_gains();
  DOUBLES_EQUAL(1e-3F, g.mimo.ts_s, 1e-9F);
  kiwi::control::DriveController<float> controller(g);
  controller.set_twist_command(Eigen::Vector3f(0.1F, 0.0F, 0.0F));
  const auto out = controller.step({Eigen::Vector3f::Zero(), Eigen::Vector3f::Zero(), true, 24.0F});
  CHECK(out.voltage_v.cwiseAbs().maxCoeff() > 0.0F);
}

// The M3 image folds its built-in set into the tick; the host's trace runs a
// copy. Bit for bit the same, or the on-target comparison would hide a fold.
TEST(CompiledGains, BuiltInGainsStepAsTheirRunTimeCopy) {
  constexpr const auto& compiled = kiwi::control::gains::ethon_realistic_20khz::kFixed;
  kiwi::control::BasicFixedPointDriveController<kiwi::control::BuiltInFixedGains<compiled>> built_in;
  kiwi::control::FixedPointDriveController copy(compiled);
  const auto twist = kiwi::control::to_fixed_twist(compiled.format, Eigen::Vector3d(1.5, 0.0, 6.0));
  built_in.set_twist_command(twist);
  copy.set_twist_command(twist);
  int mismatches = 0;
  int driven_ticks = 0;
  kiwi::test::run_shared_inputs(
      [&](const Eigen::Vector3d& increment, const Eigen::Vector3d& current, bool valid, double bus) {
        const auto in = kiwi::control::to_fixed_input(compiled.format, increment, current, valid, bus);
        const auto a = built_in.step(in);
        const auto b = copy.step(in);
        mismatches += kiwi::test::same_fixed_output(a, b) ? 0 : 1;
        driven_ticks += a.voltage != kiwi::control::FixedVector{} ? 1 : 0;
      });
  LONGS_EQUAL(0, mismatches);
  CHECK(driven_ticks > 3000);
  CHECK(built_in.integrator() == copy.integrator());
}
