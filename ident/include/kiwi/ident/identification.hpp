// What identification produces: the estimates with their standard errors, the
// regressions behind them, and the model parameters they make.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "kiwi/model/parameters.hpp"

namespace kiwi::ident {

struct Estimate {
  double value = 0.0;
  double standard_error = 0.0;  // 1σ, from the regression's covariance (delta method for derived values)
};

struct MotorIdentification {
  Estimate resistance_ohm;
  Estimate inductance_h;
  Estimate speed_constant_v_s_per_rad;      // k_e = k_t, motor side (the model's k_m_e, k_m_t)
  Estimate resultant_inertia_kg_m2;         // Θ_Σ, paper convention
  Estimate resultant_damping_nm_s_per_rad;  // B_Σ: all viscous loss of the drive block
  Estimate coulomb_wheel_nm;                // Coulomb friction torque at the wheel
  double current_offset_a = 0.0;            // current-sense offset at rest
};

struct BodyIdentification {
  Estimate mass_kg;
  Estimate yaw_inertia_kg_m2;
};

struct RegressionSummary {
  std::string name;  // e.g. "electrical motor 1"
  std::size_t rows = 0;
  double condition_number = 0.0;
  double residual_rms = 0.0;
};

// The model's parameters plus what the model leaves out but a prediction needs.
struct IdentifiedModel {
  model::Parameters parameters;
  std::array<double, 3> coulomb_wheel_nm{};
};

struct Identification {
  std::array<MotorIdentification, 3> motors{};
  BodyIdentification body;
  std::vector<RegressionSummary> regressions;
  IdentifiedModel model;
  // The electrical phase's sample period: decimated below the PWM rate
  // (is_decimated), L is not identified and stays the base file's.
  double electrical_period_s = 0.0;
  // Only the electrical phase was fitted (identify_electrical): Θ_Σ, B_Σ and
  // the body are the base file's, the Coulomb friction is not known.
  bool electrical_only = false;
  // R, L, k_e came from this file (identify_mechanics), not from the capture.
  std::string electrical_source;
};

// R, L and k_e per motor with their standard errors, as a file written by
// `kiwi-ident fit --electrical-only` at the PWM rate states them.
struct ElectricalConstants {
  std::array<MotorIdentification, 3> motors{};
  std::string source;  // the file's name, for the identified file's header
};

}  // namespace kiwi::ident
