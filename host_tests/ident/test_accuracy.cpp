// The identification's accuracy on robots it has never seen: per-wheel
// perturbations of 20-40 %, a different body, another Coulomb friction, with
// the plant's noise, quantisation and PWM steps (realistic_effects).
// Eigen and the standard headers before CppUTest (its leak checker redefines new).
#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "CppUTest/TestHarness.h"
#include "ident_fixture.hpp"
#include "kiwi/ident/fit.hpp"
#include "kiwi/ident/report.hpp"
#include "kiwi/ident/validation.hpp"

using namespace kiwi;

namespace {

double error_percent(double estimate, double truth) {
  return 100.0 * (estimate / truth - 1.0);
}

void check_within(const char* what, std::size_t wheel, double estimate, double truth, double percent) {
  const double e = error_percent(estimate, truth);
  std::printf("  %-12s %zu: %+6.2f %%\n", what, wheel, e);
  if (std::fabs(e) > percent) {
    FAIL((std::string(what) + " of wheel " + std::to_string(wheel) + " off by " + std::to_string(e) + " %")
             .c_str());
  }
}

void check_identifies(std::uint32_t perturbation_seed, double coulomb_nm) {
  const model::Parameters truth = ident::perturbed_parameters(ident_test::realistic(), perturbation_seed);
  const ident::SimulationOutcome run = ident_test::run(truth, {}, coulomb_nm, perturbation_seed);
  // The motion stays within its limits on the true robot, and short.
  CHECK(run.floor_extent.max_distance_m <= 0.5);
  CHECK(run.floor_extent.max_heading_rad <= 1.0);
  CHECK(run.motion_time_s <= 60.0);
  CHECK(run.peak_current_a <= truth.electronics.current_limit_a);

  const ident::Identification id = ident::identify(run.capture, ident_test::realistic(), {});
  const double viscous_wheel = control::PlantEffects{}.viscous_torque_nm_s_per_rad;
  for (std::size_t w = 0; w < 3; ++w) {
    const auto& m = id.motors[w];
    const auto& t = truth.motors[w];
    check_within("R", w + 1, m.resistance_ohm.value, t.resistance_ohm, 2.0);
    check_within("L", w + 1, m.inductance_h.value, t.inductance_h, 2.0);
    check_within("k_e", w + 1, m.speed_constant_v_s_per_rad.value, t.speed_constant_v_s_per_rad, 2.0);
    check_within("Theta_Sigma", w + 1, m.resultant_inertia_kg_m2.value, t.resultant_inertia_kg_m2, 5.0);
    // The model's B_Σ holds every viscous loss: the plant's wheel friction reflected by n1 as well.
    check_within("B_Sigma", w + 1, m.resultant_damping_nm_s_per_rad.value,
                 t.resultant_damping_nm_s_per_rad + truth.gear_ratio * viscous_wheel, 5.0);
    check_within("Coulomb", w + 1, m.coulomb_wheel_nm.value, coulomb_nm, 10.0);
    // The reported uncertainty is an honest bound here: well under the tolerances.
    CHECK(m.resistance_ohm.standard_error < 0.01 * m.resistance_ohm.value);
  }
  check_within("mass", 0, id.body.mass_kg.value, truth.body.mass_kg, 5.0);
  check_within("yaw inertia", 0, id.body.yaw_inertia_kg_m2.value,
               0.5 * truth.body.mass_kg * truth.body.radius_m * truth.body.radius_m, 5.0);

  const ident::ValidationResult held_out = ident::validate(run.capture, ident::Phase::validation, id.model);
  for (const auto& o : held_out.outputs) {
    std::printf("  fit %-14s %6.2f %%\n", o.name.c_str(), o.fit_percent);
    CHECK(o.fit_percent >= 90.0);
  }
}

// The procedure's electrical phase alone (the PWM rate), recorded on `truth`
// with the noise of `seed`, as `kiwidrive identify --electrical-only` does.
ident::Capture electrical_phase_of(const model::Parameters& truth, std::uint32_t seed) {
  ident::ProcedureSettings settings;
  settings.seed = seed;
  std::vector<ident::PhaseExcitation> electrical;
  for (const auto& phase : ident::procedure_excitations(ident_test::realistic(), settings)) {
    if (phase.phase == ident::Phase::electrical) {
      electrical.push_back(phase);
    }
  }
  return ident::simulate_procedure(ident_test::robot(truth, 0.15, seed), electrical).capture;
}

}  // namespace

TEST_GROUP(IdentificationAccuracy){};

TEST(IdentificationAccuracy, HeavierSlowerRobotWithLightFriction) {
  check_identifies(4, 0.1);
}

TEST(IdentificationAccuracy, AnotherRobotWithStrongFriction) {
  check_identifies(7, 0.2);
}

// An electrical phase recorded at a drive's 1 kHz tick (kiwi-fw, the HIL
// images): R and k_e from the settled samples, L left at the base file's.
// Motor 3 of seed 4 settles lifted in about 5 ticks, so its speed changes
// within a tick's mean: R came out 2.3 % high from a smoothed speed.
TEST(IdentificationAccuracy, ElectricalPhaseAtAOneKilohertzTick) {
  const model::Parameters truth = ident::perturbed_parameters(ident_test::realistic(), 4);
  ident::ProcedureSettings settings;
  settings.seed = 4;
  settings.electrical_period_s = 1e-3;
  std::vector<ident::PhaseExcitation> phases;  // what identify needs: no commissioning, no held-out run
  for (const auto& phase : ident::procedure_excitations(ident_test::realistic(), settings)) {
    if (phase.phase != ident::Phase::commissioning && phase.phase != ident::Phase::validation) {
      phases.push_back(phase);
    }
  }
  const ident::SimulationOutcome run = ident::simulate_procedure(ident_test::robot(truth, 0.15, 4), phases);
  const ident::Identification id = ident::identify(run.capture, ident_test::realistic(), {});
  for (std::size_t w = 0; w < 3; ++w) {
    const auto& m = id.motors[w];
    const auto& t = truth.motors[w];
    check_within("R", w + 1, m.resistance_ohm.value, t.resistance_ohm, 2.0);
    check_within("k_e", w + 1, m.speed_constant_v_s_per_rad.value, t.speed_constant_v_s_per_rad, 2.0);
    DOUBLES_EQUAL(ident_test::realistic().motors[w].inductance_h, m.inductance_h.value, 0.0);
  }
}

// The two robots whose fast lifted wheels the speed smoothing's lag biased
// most (seed 3 motor 1 L −1.07 %, seed 4 motor 3 L −1.04 % and R +0.28 % with
// R and L fitted against the widely smoothed speed): now every R and L within
// 0.4 % (measured at worst 0.07 % and 0.17 % over seeds 1-8).
TEST(IdentificationAccuracy, ElectricalFitHasNoSmoothingLagOnFastWheels) {
  const model::Parameters base = ident_test::realistic();
  for (const std::uint32_t seed : {3U, 4U}) {
    const model::Parameters truth = ident::perturbed_parameters(base, seed);
    const ident::Identification id = ident::identify_electrical(electrical_phase_of(truth, seed), base, {});
    for (std::size_t w = 0; w < 3; ++w) {
      const auto& m = id.model.parameters.motors[w];
      check_within("R", w + 1, m.resistance_ohm, truth.motors[w].resistance_ohm, 0.4);
      check_within("L", w + 1, m.inductance_h, truth.motors[w].inductance_h, 0.4);
    }
  }
}

// The electrical phase alone at the PWM rate, as `kiwidrive identify
// --electrical-only` records it on a drive ticking at 20 kHz: R, L, k_e
// identified, everything else the base file's, and the file says which.
TEST(IdentificationAccuracy, ElectricalPhaseAloneAtThePwmRate) {
  const model::Parameters truth = ident::perturbed_parameters(ident_test::realistic(), 4);
  const model::Parameters base = ident_test::realistic();
  const ident::Identification id = ident::identify_electrical(electrical_phase_of(truth, 4), base, {});
  CHECK(id.electrical_only);
  for (std::size_t w = 0; w < 3; ++w) {
    const auto& m = id.model.parameters.motors[w];
    const auto& t = truth.motors[w];
    check_within("R", w + 1, m.resistance_ohm, t.resistance_ohm, 2.0);
    check_within("L", w + 1, m.inductance_h, t.inductance_h, 2.0);
    check_within("k_e", w + 1, m.speed_constant_v_s_per_rad, t.speed_constant_v_s_per_rad, 2.0);
    DOUBLES_EQUAL(m.speed_constant_v_s_per_rad, m.torque_constant_nm_per_a, 0.0);
    DOUBLES_EQUAL(base.motors[w].resultant_inertia_kg_m2, m.resultant_inertia_kg_m2, 0.0);
    DOUBLES_EQUAL(base.motors[w].resultant_damping_nm_s_per_rad, m.resultant_damping_nm_s_per_rad, 0.0);
  }
  DOUBLES_EQUAL(base.body.mass_kg, id.model.parameters.body.mass_kg, 0.0);
  DOUBLES_EQUAL(base.body.radius_m, id.model.parameters.body.radius_m, 0.0);
  LONGS_EQUAL(6, id.regressions.size());  // two electrical regressions per motor (k_e; R and L), nothing else

  const std::string file = ident::format_identified_parameters(id, "capture.csv");
  const auto has = [&file](const std::string& text) {
    CHECK_TEXT(file.find(text) != std::string::npos, ("no '" + text + "' in\n" + file).c_str());
  };
  has("\n# identified,L_3,");
  has("\n# identified,k_m_e_3,");
  has("\n# not identified,Theta_Sigma_1,");
  has("\n# not identified,B_Sigma_2,");
  has("\n# not identified,m_r,");
  has("\n# not identified,Theta_z,");
  has("\n# Coulomb friction (coulomb_1): not identified");
  CHECK(file.find("# identified,coulomb_") == std::string::npos);
}

// A drive that ticks slower than the PWM rate (kiwi-fw's 1 kHz) gives no L
// in the whole procedure. Its electrical phase alone at 20 kHz, written by
// `fit --electrical-only`, then gives R, L, k_e, and the blocks and floor
// phases of a 1 kHz run are fitted with them (`fit --electrical-from`).
TEST(IdentificationAccuracy, MechanicsAtOneKilohertzWithTheElectricalFileOfThePwmRate) {
  const model::Parameters truth = ident::perturbed_parameters(ident_test::realistic(), 4);
  const model::Parameters base = ident_test::realistic();
  const ident::Identification electrical =
      ident::identify_electrical(electrical_phase_of(truth, 4), base, {});
  std::istringstream file(ident::format_identified_parameters(electrical, "capture.csv"));
  const ident::ElectricalConstants constants =
      ident::parse_electrical_constants(file, "electrical.csv", base);

  ident::ProcedureSettings settings;
  settings.seed = 4;
  settings.electrical_period_s = 1e-3;
  std::vector<ident::PhaseExcitation> phases;
  for (const auto& phase : ident::procedure_excitations(base, settings)) {
    if (phase.phase == ident::Phase::blocks || phase.phase == ident::Phase::floor) {
      phases.push_back(phase);
    }
  }
  const double coulomb_nm = 0.15;
  const ident::SimulationOutcome run =
      ident::simulate_procedure(ident_test::robot(truth, coulomb_nm, 4), phases);
  const ident::Identification id = ident::identify_mechanics(run.capture, base, constants, {});
  const double viscous_wheel = control::PlantEffects{}.viscous_torque_nm_s_per_rad;
  for (std::size_t w = 0; w < 3; ++w) {
    const auto& m = id.model.parameters.motors[w];
    const auto& e = electrical.motors[w];
    // As the file states them (six significant digits), standard errors too.
    DOUBLES_EQUAL(e.resistance_ohm.value, m.resistance_ohm, 1e-5 * m.resistance_ohm);
    DOUBLES_EQUAL(e.inductance_h.value, m.inductance_h, 1e-5 * m.inductance_h);
    DOUBLES_EQUAL(e.speed_constant_v_s_per_rad.value, m.speed_constant_v_s_per_rad,
                  1e-5 * m.speed_constant_v_s_per_rad);
    DOUBLES_EQUAL(e.inductance_h.standard_error, id.motors[w].inductance_h.standard_error,
                  1e-5 * e.inductance_h.standard_error);
    check_within("L", w + 1, m.inductance_h, truth.motors[w].inductance_h, 2.0);
    check_within("Theta_Sigma", w + 1, m.resultant_inertia_kg_m2, truth.motors[w].resultant_inertia_kg_m2,
                 5.0);
    check_within("B_Sigma", w + 1, m.resultant_damping_nm_s_per_rad,
                 truth.motors[w].resultant_damping_nm_s_per_rad + truth.gear_ratio * viscous_wheel, 5.0);
    check_within("Coulomb", w + 1, id.motors[w].coulomb_wheel_nm.value, coulomb_nm, 10.0);
  }
  check_within("m_r", 0, id.model.parameters.body.mass_kg, truth.body.mass_kg, 5.0);
  check_within("Theta_z", 0, id.model.parameters.body.yaw_inertia_kg_m2(), truth.body.yaw_inertia_kg_m2(),
               5.0);

  const std::string whole = ident::format_identified_parameters(id, "whole.csv");
  const auto has = [&whole](const std::string& text) {
    CHECK_TEXT(whole.find(text) != std::string::npos, ("no '" + text + "' in\n" + whole).c_str());
  };
  has("# R, L and k_e per motor are those of electrical.csv");
  has("\n# identified,L_2,");
  has(",H,from electrical.csv (kiwi-ident fit --electrical-only)\n");
  has("\n# identified,Theta_Sigma_3,");
  has("\n# identified,coulomb_1,");
  CHECK(whole.find("# not identified") == std::string::npos);
}
