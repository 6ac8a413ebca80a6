// The capture record: what the drive records per tick during an excitation,
// and the CSV form the host reads and writes.
//
// Sample k holds the encoder increment counted from the start of tick k-1 to
// the start of tick k, the current, and the voltage applied from the start of
// tick k to the start of tick k+1 (duty × measured bus voltage, after PWM
// quantisation). The current is the mean of the drive's PWM-rate current
// samples over the tick before sample k: at the PWM rate (the electrical
// phase) that is the one sample taken at the start of tick k; a capture
// decimated to the control rate averages, which keeps the current's sub-tick
// transients. Phases name the procedure's steps; a phase starts with the robot
// at rest and at least kQuietTicks ticks at 0 V, from which the current-sense
// offsets are taken.
#pragma once

#include <array>
#include <cstdint>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

namespace kiwi::ident {

enum class Phase : std::uint8_t {
  commissioning,  // per-channel pulses, wiring check
  electrical,     // wheels lifted, steps + PRBS at the PWM rate
  blocks,         // wheels lifted, motion at the control rate: drive-block mechanics
  floor,          // on the floor, zero-mean motion: body mass and inertia
  validation,     // on the floor, a held-out motion sequence
};

inline constexpr std::size_t kQuietTicks = 20;
// The drive's PWM period, at which it samples the current; a capture at a
// longer period is decimated and records the mean current.
inline constexpr double kPwmPeriodS = 50e-6;
[[nodiscard]] inline bool is_decimated(double period_s) {
  return period_s > 1.5 * kPwmPeriodS;
}

const char* phase_name(Phase phase);

struct CaptureSample {
  Phase phase = Phase::electrical;
  double period_s = 0.0;
  std::array<double, 3> voltage_v{};
  std::array<double, 3> current_a{};
  std::array<std::int32_t, 3> encoder_increment{};
};

struct Capture {
  std::vector<std::string> comments;  // free text, written as "# ..." lines
  std::vector<CaptureSample> samples;

  // The samples of one phase, in order (empty if the capture has none).
  [[nodiscard]] std::vector<CaptureSample> phase(Phase which) const;
  [[nodiscard]] bool has_phase(Phase which) const;
};

// A capture file the user must fix; what() reads "FILE:LINE: reason".
class CaptureError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

void write_capture(std::ostream& out, const Capture& capture);
Capture read_capture(std::istream& in, const std::string& name_for_messages);
Capture load_capture(const std::string& path);
void save_capture(const std::string& path, const Capture& capture);

}  // namespace kiwi::ident
