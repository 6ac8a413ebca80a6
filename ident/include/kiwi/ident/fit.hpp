// The estimator. Least squares on the discretised equations, one regression
// per step of the procedure, each on its own phase of the capture:
//   electrical (wheels lifted, PWM-rate samples), per motor, exact ZOH
//   discretisation with the speed constant over a tick:
//     i[k+1] = a i[k] + b u[k] + c ω̄[k] + d,  a = e^(-RT/L), b = (1-a)/R,
//     c = -b k_e/n1, d = (1-a)·offset
//   blocks (wheels lifted, so M = 0), per wheel, Gaussian-filtered signals:
//     k_t i = Θ_Σ ω̇ + B_Σ ω + n1 c_w sign(ω)
//   floor, all wheels stacked, Θ_Σ, B_Σ, c_w known:
//     k_t i − Θ_Σ ω̇ − B_Σ ω − n1 c_w sign(ω) = n1 [Tᵀ diag(m, m, J_z) T ω̇ + Tᵀ m (ω×v)]
// Refuses (Refusal, with a reason the user can act on) rather than return a
// doubtful estimate.
#pragma once

#include <stdexcept>
#include <string>

#include "kiwi/ident/capture.hpp"
#include "kiwi/ident/identification.hpp"
#include "kiwi/ident/least_squares.hpp"
#include "kiwi/model/parameters.hpp"

namespace kiwi::ident {

class Refusal : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct FitSettings {
  double max_condition_number = 1e4;         // of the column-normalised regressor
  double max_relative_standard_error = 0.2;  // of every regression estimate
  // Floor: share of the torque each of m_r, J_z explains (fit.cpp); a 1 %
  // systematic torque error may move an estimate by 1 / share (here 29 %).
  double min_torque_share = 0.035;
  double min_voltage_std_v = 0.3;     // below: excitation too small
  double saturation_fraction = 0.01;  // samples at ≥ 98 % of the bus voltage
  double min_current_std_a = 0.1;     // below: no current response (open lead)
  double min_speed_rad_s = 2.0;       // friction rows: wheel faster than this, one sign
  // The electrical fit's speed: for k_e, smoothed widely (quantisation
  // averaged); for R and L, with k_e's back-EMF known, hardly (no lag).
  double electrical_speed_sigma_s = 1e-3;
  double electrical_lag_sigma_s = 1e-4;
  double blocks_sigma_s = 4e-3;  // lifted wheels: fast (15 ms), large accelerations
  // On the floor accelerations are small against the encoder's quantisation:
  // a narrower filter's noisy ω̇ biases the inertias low (errors in variables).
  double floor_sigma_s = 12e-3;
  double min_turning_fraction = 0.15;  // of samples with the wheel turning; below: stalled
  // Slip check (fit.cpp): the floor torque balance integrated over windows,
  // rigid against one wheel allowed to spin; a wheel slipped when its
  // residual per equation drops by more than this factor (rigid: about 1).
  double slip_window_s = 0.2;
  double slip_residual_drop = 2.0;
  double min_fit_percent = 90.0;  // held-out NRMSE fit, every output
};

// Identifies everything from a capture with electrical, blocks and floor
// phases. `base` gives what is not identified: geometry, gear ratio, encoder
// counts, electronics. Throws Refusal.
Identification identify(const Capture& capture, const model::Parameters& base, const FitSettings& settings);

// The electrical phase alone (no other phase is read): R, k_e and, at the PWM
// rate, L per motor. Θ_Σ, B_Σ, mass and yaw inertia are the base file's, the
// Coulomb friction is unknown; Identification::electrical_only says so.
Identification identify_electrical(const Capture& capture, const model::Parameters& base,
                                   const FitSettings& settings);

// The blocks and floor phases with R, L, k_e given (ElectricalConstants): a
// drive whose tick is slower than the PWM rate gives no L in the whole
// procedure, so its electrical phase is recorded alone at the PWM rate
// first. The capture's electrical phase, if any, is not read.
Identification identify_mechanics(const Capture& capture, const model::Parameters& base,
                                  const ElectricalConstants& electrical, const FitSettings& settings);

// Refuses a regression whose estimates the capture does not determine: the
// column-normalised regressor's condition number above its limit, or an
// estimate's standard error above its share of the estimate. `name` leads the reason.
void require_identifiable(const LeastSquaresResult& fit, const std::string& name,
                          const FitSettings& settings);

// Current-sense offsets from a phase's quiet lead-in; throws Refusal without one.
std::array<double, 3> quiet_offsets(const std::vector<CaptureSample>& samples, const char* phase);

}  // namespace kiwi::ident
