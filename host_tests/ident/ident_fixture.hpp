// Shared by the identification tests: the shipped realistic set, and one
// simulated run of the whole procedure per process (it takes a few seconds).
#pragma once

#include <string>

#include "kiwi/model/parameter_file.hpp"
#include "procedure.hpp"

namespace ident_test {

inline kiwi::model::Parameters realistic() {
  return kiwi::model::load_parameters(std::string(KIWI_MODEL_PARAMS_DIR) + "/ethon-realistic.csv");
}

inline kiwi::ident::SimulationOutcome run(const kiwi::model::Parameters& truth,
                                          const kiwi::hil::WiringFaults& faults, double coulomb_nm,
                                          std::uint32_t seed) {
  kiwi::ident::SimulatedRobot robot;
  robot.truth = truth;
  robot.effects = kiwi::hil::realistic_effects(seed);
  robot.effects.coulomb_torque_nm = coulomb_nm;
  robot.faults = faults;
  kiwi::ident::ProcedureSettings settings;
  settings.seed = seed;
  return kiwi::ident::simulate_procedure(robot, kiwi::ident::procedure_excitations(realistic(), settings));
}

}  // namespace ident_test
