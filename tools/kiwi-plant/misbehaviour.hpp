// kiwi-plant's misbehaviour options, apart from its parser so that any parser
// can fill them: wiring faults and per-wheel drive-block overrides
// (asymmetric motors), and a wheel that slips on the floor.
//
//   --reverse-motor N      motor N's leads swapped
//   --reverse-encoder N    encoder N counts backwards
//   --swap-motors A,B      the motor cables of channels A and B swapped
//   --dead-encoder N       encoder N never counts
//   --open-lead N          motor N not connected
//   --wheel-param N:NAME=VALUE   wheel N's NAME (R, L, k_m (k_t = k_e), Theta_Sigma,
//                          B_Sigma; SI units) instead of the parameter file's
//   --wheel-grip N:MU      wheel N grips the floor with friction coefficient MU
//                          (normal load m_r·g/3): beyond μ·m_r·g/3·r at the wheel
//                          it spins against the floor (a dusty floor, worn rollers)
// Wheels and channels are numbered 1..3 as in the parameter files.
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "kiwi/control/plant_simulator.hpp"
#include "kiwi/model/parameters.hpp"
#include "wiring_faults.hpp"

namespace kiwi::hil {

struct WheelOverride {
  std::size_t wheel = 0;  // 0-based
  std::string name;
  double value = 0.0;
};

struct Misbehaviour {
  WiringFaults faults;
  std::vector<WheelOverride> overrides;
  std::array<double, 3> grip_coefficient{HUGE_VAL, HUGE_VAL, HUGE_VAL};  // infinity: never slips
};

// Applies one option; returns false if `option` is not a misbehaviour
// option, throws std::invalid_argument with a message for a bad value.
bool parse_misbehaviour_option(const std::string& option, const std::string& value,
                               Misbehaviour& misbehaviour);

// The parameters with the overrides applied; throws std::invalid_argument.
model::Parameters apply_overrides(const model::Parameters& parameters,
                                  const std::vector<WheelOverride>& overrides);

// The plant's effects with the wheels' traction limits when a wheel's grip
// is limited (wheel slip switched on), else `effects` unchanged.
control::PlantEffects with_grip(const control::PlantEffects& effects, const Misbehaviour& misbehaviour,
                                const model::Parameters& parameters);

// One line for the start-up banner ("" when the plant is wired right).
std::string describe(const Misbehaviour& misbehaviour);

inline constexpr const char* kMisbehaviourUsage =
    "                  [--reverse-motor N] [--reverse-encoder N] [--swap-motors A,B] [--dead-encoder N]\n"
    "                  [--open-lead N] [--wheel-param N:NAME=VALUE] [--wheel-grip N:MU]\n";

}  // namespace kiwi::hil
