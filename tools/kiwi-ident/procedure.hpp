// The identification procedure's excitations (what the drive will run) and
// their simulation on kiwi-plant's drivetrain, which writes the capture the
// drive would record: the offline stand-in for the drive and its CAN download.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "drivetrain_plant.hpp"
#include "kiwi/control/plant_simulator.hpp"
#include "kiwi/ident/capture.hpp"
#include "kiwi/ident/commissioning.hpp"
#include "kiwi/ident/excitation.hpp"
#include "kiwi/model/parameters.hpp"

namespace kiwi::ident {

struct PhaseExcitation {
  Phase phase = Phase::electrical;
  double period_s = 0.0;
  std::vector<std::array<double, 3>> voltage_v;  // quiet lead-in included; feedforward when tracked
  std::vector<WheelReference> tracked;           // empty, or one per tick: the runner tracks these angles
};

struct ProcedureSettings {
  double electrical_period_s = 50e-6;   // the PWM period: the drive's control tick
  double mechanical_period_s = 1e-3;    // blocks and floor, decimated capture (a multiple of the PWM period)
  double coulomb_guess_wheel_nm = 0.1;  // feedforward of the motion sequences
  MotionLimits limits;
  double limit_margin = 0.5;  // plan to this share of the limits: the true robot differs from the nominal
  std::uint32_t seed = 1;
  CommissioningSettings commissioning;
};

// The excitations of the procedure, designed from the nominal parameters:
// commissioning pulses, electrical steps + PRBS, lifted-wheel steps + chirp,
// floor motion, held-out floor motion.
std::vector<PhaseExcitation> procedure_excitations(const model::Parameters& nominal,
                                                   const ProcedureSettings& settings);

struct SimulatedRobot {
  model::Parameters truth;
  control::PlantEffects effects;
  hil::WiringFaults faults;
};

struct SimulationOutcome {
  Capture capture;
  PoseExtent floor_extent;  // the largest excursion from the start over the floor phases
  double peak_current_a = 0.0;
  double motion_time_s = 0.0;
};

// Runs each phase on a fresh plant stepped at the PWM period (robot at rest
// at its start; for the lifted phases without the body), recording as the
// drive would: a phase at a longer period holds each voltage for its tick and
// records the mean of the PWM-rate current samples.
SimulationOutcome simulate_procedure(const SimulatedRobot& robot, const std::vector<PhaseExcitation>& phases,
                                     double pwm_period_s = 50e-6);

}  // namespace kiwi::ident

namespace kiwi::ident {

// A robot the fitter has never seen: every wheel's R, L, k_e (= k_t), Θ_Σ and
// B_Σ off by 20-40 % either way, and the body's mass and radius likewise;
// deterministic in the seed.
model::Parameters perturbed_parameters(const model::Parameters& base, std::uint32_t seed);

}  // namespace kiwi::ident
