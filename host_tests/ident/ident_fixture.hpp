// Shared by the identification tests: the shipped realistic set, and one
// simulated run of the whole procedure per process (it takes a few seconds).
#pragma once

#include <string>
#include <vector>

#include "kiwi/model/parameter_file.hpp"
#include "procedure.hpp"

namespace ident_test {

inline kiwi::model::Parameters realistic() {
  return kiwi::model::load_parameters(std::string(KIWI_MODEL_PARAMS_DIR) + "/ethon-realistic.csv");
}

// The realistic robot of the accuracy tests, with what a test changes on top.
inline kiwi::ident::SimulatedRobot robot(const kiwi::model::Parameters& truth, double coulomb_nm,
                                         std::uint32_t seed) {
  kiwi::ident::SimulatedRobot robot;
  robot.truth = truth;
  robot.effects = kiwi::hil::realistic_effects(seed);
  robot.effects.coulomb_torque_nm = coulomb_nm;
  return robot;
}

// `capture` with its floor phase simulated again, on `robot` with the
// procedure `settings` give: what a floor run of another robot or another
// excitation records, without simulating the lifted phases again.
inline kiwi::ident::Capture with_floor_of(const kiwi::ident::Capture& capture,
                                          const kiwi::ident::SimulatedRobot& robot,
                                          const kiwi::ident::ProcedureSettings& settings) {
  std::vector<kiwi::ident::PhaseExcitation> floor;
  for (const auto& phase : kiwi::ident::procedure_excitations(realistic(), settings)) {
    if (phase.phase == kiwi::ident::Phase::floor) {
      floor.push_back(phase);
    }
  }
  kiwi::ident::Capture out;
  for (const auto& s : capture.samples) {
    if (s.phase != kiwi::ident::Phase::floor) {
      out.samples.push_back(s);
    }
  }
  const kiwi::ident::Capture simulated = kiwi::ident::simulate_procedure(robot, floor).capture;
  out.samples.insert(out.samples.end(), simulated.samples.begin(), simulated.samples.end());
  return out;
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
