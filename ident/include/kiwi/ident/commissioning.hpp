// The wiring check, host side: from a capture of small voltage pulses, one
// channel at a time (+U, rest, −U, rest), with the robot on the floor, decide
// per channel the motor's polarity, the encoder's direction and counts per
// wheel revolution, a dead encoder or an open motor lead, and which wheel each
// channel's motor drives.
//
// Why the floor: on lifted wheels an encoder sees only its own motor, so a
// reversed motor and a reversed encoder look alike. On the floor the body
// couples the wheels (mass matrix, eq. 24): a pulse on one wheel turns the
// others in directions the geometry predicts, which separates the two.
// The check cannot see a fault that every channel shares in the same way
// (all motors and all encoders reversed, or motor and encoder cables both
// moved to another channel together): the robot then moves mirrored or turned,
// which only an outside observer notices.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "kiwi/ident/capture.hpp"
#include "kiwi/model/parameters.hpp"

namespace kiwi::ident {

struct CommissioningSettings {
  double pulse_v = 6.0;
  double pulse_s = 0.25;
  double rest_s = 0.35;
  double period_s = 1e-3;
  double min_counts = 20.0;         // an encoder response smaller than this is no response
  double open_lead_fraction = 0.1;  // mean |i| below this share of U/R: no current
  // Counts per wheel revolution: the encoder's counts regressed on the
  // back-EMF's angle, one row per window of this length (the voltage equation
  // summed over it, so encoder quantisation and di/dt noise do not add up).
  double counts_window_s = 0.02;
  // An estimate whose 95 % interval is wider than this share of it is reported as not estimated.
  double counts_max_uncertainty = 0.2;
  // The angle comes through the data sheet's k_e (±40 % on a real motor), which
  // scales the estimate by k_e,sheet / k_e,true: a mismatch is a fault only when
  // an estimated figure's interval lies wholly outside that band (×1 instead of
  // ×4 quadrature counting, a gear stage left out).
  double speed_constant_tolerance = 0.4;
};

// The pulse schedule, with its quiet lead-in, one row per tick.
std::vector<std::array<double, 3>> commissioning_voltages(const CommissioningSettings& settings);

enum class WiringFault {
  open_lead,
  dead_encoder,
  swapped_motors,
  motor_reversed,
  encoder_reversed,
  counts_mismatch,
  undecided
};

struct WiringFinding {
  WiringFault fault = WiringFault::undecided;
  std::size_t channel = 0;  // 0-based
  std::string message;      // what the user does about it
};

// An encoder's counts per wheel revolution, as the commissioning pulses show them.
struct CountsPerRevolution {
  double value = 0.0;        // 0: no regression (no current, dead encoder, too few samples)
  double uncertainty = 0.0;  // half-width of the regression's 95 % interval (k_e's error not included)
  bool estimated = false;    // value > 0 and uncertainty within counts_max_uncertainty of it
};

struct CommissioningReport {
  std::vector<WiringFinding> findings;
  std::array<int, 3> motor_polarity{1, 1, 1};                 // per channel
  std::array<int, 3> encoder_direction{1, 1, 1};              // per encoder
  std::array<std::size_t, 3> encoder_of_channel{0, 1, 2};     // the encoder of the wheel channel c drives
  std::array<CountsPerRevolution, 3> counts_per_wheel_rev{};  // per encoder
  [[nodiscard]] bool wiring_ok() const { return findings.empty(); }
  [[nodiscard]] bool has(WiringFault fault, std::size_t channel) const;
};

// `nominal` gives the geometry, gear ratio, body and motor constants the
// expected responses are computed from (the data sheet values do).
CommissioningReport analyse_commissioning(const Capture& capture, const model::Parameters& nominal,
                                          const CommissioningSettings& settings);

}  // namespace kiwi::ident
