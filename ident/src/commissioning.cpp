#include "kiwi/ident/commissioning.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "kiwi/ident/fit.hpp"
#include "kiwi/ident/least_squares.hpp"
#include "kiwi/ident/model_simulator.hpp"
#include "kiwi/protocol/parameter_table.hpp"

namespace kiwi::ident {

namespace {

constexpr double kPi = 3.14159265358979323846;
// Samples of a pulse cut short, after its rise, that tell an open winding:
// the drive's own check stops it after 20 ms.
constexpr std::size_t kOpenLeadMinTicks = 5;
// Samples at 0 V a capture may end with after a pulse the drive stopped.
constexpr std::size_t kStopTicks = 3;

// The drive's parameter that corrects a channel's wiring, by its name in the
// drive's own table (a renamed parameter fails the build here).
static_assert(static_cast<int>(protocol::ParameterIndex::motor_3_polarity) ==
                  static_cast<int>(protocol::ParameterIndex::motor_1_polarity) + 2 &&
              static_cast<int>(protocol::ParameterIndex::encoder_3_direction) ==
                  static_cast<int>(protocol::ParameterIndex::encoder_1_direction) + 2);
std::string drive_parameter(protocol::ParameterIndex first_channel, std::size_t channel) {
  return protocol::kParameterSpecs[static_cast<std::size_t>(first_channel) + channel].name;
}

std::string how_to_set(const std::string& name) {
  return " (`kiwidrive params set " + name + " -1`, then `kiwidrive params save`)";
}

std::string number(double value, int precision = 3) {
  std::ostringstream out;
  out.precision(precision);
  out << value;
  return out.str();
}

std::string whole(double value) {
  return std::to_string(std::lround(value));
}

struct Span {
  std::size_t positive_begin = 0, negative_begin = 0, end = 0;
};

// Each channel's span: from its first non-zero voltage to the next channel's.
std::array<Span, 3> find_spans(const std::vector<CaptureSample>& samples) {
  std::array<std::size_t, 3> first{};
  std::array<std::size_t, 3> negative{};
  for (std::size_t c = 0; c < 3; ++c) {
    first[c] = samples.size();
    negative[c] = samples.size();
    for (std::size_t k = 0; k < samples.size(); ++k) {
      if (samples[k].voltage_v[c] > 0.0 && first[c] == samples.size()) {
        first[c] = k;
      }
      if (samples[k].voltage_v[c] < 0.0 && first[c] != samples.size()) {
        negative[c] = k;
        break;
      }
    }
    if (first[c] == samples.size() || negative[c] == samples.size()) {
      throw Refusal("commissioning phase: channel " + std::to_string(c + 1) +
                    " has no +U then -U pulse: record the pulse schedule of commissioning_voltages");
    }
  }
  std::array<Span, 3> spans;
  for (std::size_t c = 0; c < 3; ++c) {
    spans[c].positive_begin = first[c];
    spans[c].negative_begin = negative[c];
    spans[c].end = samples.size();
    for (std::size_t d = 0; d < 3; ++d) {
      if (first[d] > first[c]) {
        spans[c].end = std::min(spans[c].end, first[d]);
      }
    }
  }
  return spans;
}

// One past the last tick of channel c's pulse that runs at tick `from`: the
// first tick before `limit` at 0 V on c, else `limit`.
std::size_t pulse_end(const std::vector<CaptureSample>& samples, std::size_t c, std::size_t from,
                      std::size_t limit) {
  std::size_t end = from;
  while (end < limit && samples[end].voltage_v[c] != 0.0) {
    ++end;
  }
  return end;
}

// Response of encoder j to channel c: counts in the + half minus the − half, halved.
std::array<std::array<double, 3>, 3> responses(const std::vector<std::array<double, 3>>& increments,
                                               const std::array<Span, 3>& spans) {
  std::array<std::array<double, 3>, 3> e{};
  for (std::size_t c = 0; c < 3; ++c) {
    for (std::size_t j = 0; j < 3; ++j) {
      double plus = 0.0;
      double minus = 0.0;
      for (std::size_t k = spans[c].positive_begin; k < spans[c].negative_begin; ++k) {
        plus += increments[k][j];
      }
      for (std::size_t k = spans[c].negative_begin; k < spans[c].end; ++k) {
        minus += increments[k][j];
      }
      e[j][c] = 0.5 * (plus - minus);
    }
  }
  return e;
}

// Counts per wheel revolution of encoder j from channel c's two pulses. Per
// window of ticks [a, b) the voltage equation summed over the window,
//   T·Σu − L·(i_b − i_a) = R·T·Σi + k_e·Δφ_motor,   Δφ_wheel = n_1·Δφ_motor = N / c,
// gives the counts N = c/k_e,wheel·(T·Σu − L·Δi) − c·R/k_e,wheel·T·Σi: a
// regression of N on the two back-EMF terms, with R fitted alongside (a few
// per cent of error in R is most of a slow wheel's back-EMF), and a constant
// for the error of the current-sense offset (R·δi, the same in every window).
// It holds whatever the wheel's mechanics, so the body and friction do not matter.
CountsPerRevolution counts_regression(const std::vector<CaptureSample>& samples, double offset, std::size_t c,
                                      std::size_t j, const std::array<std::size_t, 2>& pulse_begins,
                                      const model::Parameters& nominal,
                                      const CommissioningSettings& settings) {
  const double period = samples.front().period_s;
  const double ke_wheel = nominal.motors[c].speed_constant_v_s_per_rad / nominal.gear_ratio;
  const double inductance = nominal.motors[c].inductance_h;
  const auto window = static_cast<std::size_t>(std::max(1L, std::lround(settings.counts_window_s / period)));
  struct Row {
    double back_emf_angle, current_angle, counts;
    bool follows;  // the previous row is this pulse's previous window
  };
  std::vector<Row> rows;
  for (const std::size_t begin : pulse_begins) {
    // At most the last sample: a window's counts come from the sample after its ticks.
    const std::size_t end = pulse_end(samples, c, begin, samples.size() - 1);
    // From the pulse's third tick: the first two hold the electrical rise,
    // which tick-mean currents do not resolve for L·Δi. Sample m+1 holds
    // tick m's counts and mean current (capture.hpp).
    for (std::size_t a = begin + 2; a + window <= end; a += window) {
      const std::size_t b = a + window;
      double volt_seconds = 0.0;
      double amp_seconds = 0.0;
      double counts = 0.0;
      for (std::size_t m = a; m < b; ++m) {
        volt_seconds += samples[m].voltage_v[c] * period;
        amp_seconds += (samples[m + 1].current_a[c] - offset) * period;
        counts += samples[m + 1].encoder_increment[j];
      }
      const double di = samples[b].current_a[c] - samples[a].current_a[c];
      rows.push_back(
          {(volt_seconds - inductance * di) / ke_wheel, amp_seconds / ke_wheel, counts, a != begin + 2});
    }
  }
  CountsPerRevolution out;
  const auto n = static_cast<Eigen::Index>(rows.size());
  if (n < 6) {
    return out;
  }
  Eigen::MatrixXd x(n, 3);
  Eigen::VectorXd y(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const Row& row = rows[static_cast<std::size_t>(k)];
    x(k, 0) = row.back_emf_angle;
    x(k, 1) = row.current_angle;
    x(k, 2) = 1.0;
    y(k) = row.counts;
  }
  const LeastSquaresResult fit = least_squares(x, y);
  if (!std::isfinite(fit.condition_number) || !std::isfinite(fit.theta(0))) {
    return out;
  }
  // Neighbouring windows' residuals correlate a little on simulated robots,
  // which OLS's standard error assumes they do not: widen it as for AR(1)
  // noise, or the interval misses the truth too often.
  const Eigen::VectorXd residual = y - x * fit.theta;
  double lagged = 0.0;
  for (Eigen::Index k = 1; k < n; ++k) {
    if (rows[static_cast<std::size_t>(k)].follows) {
      lagged += residual(k) * residual(k - 1);
    }
  }
  const double rho = std::clamp(lagged / std::max(residual.squaredNorm(), 1e-300), 0.0, 0.9);
  const double standard_error = fit.standard_error(0) * std::sqrt((1.0 + rho) / (1.0 - rho));
  out.value = 2.0 * kPi * std::fabs(fit.theta(0));
  out.uncertainty = 2.0 * 2.0 * kPi * standard_error;  // two standard errors: about 95 %
  out.estimated = out.value > 0.0 && out.uncertainty <= settings.counts_max_uncertainty * out.value;
  return out;
}

std::string open_lead_message(std::size_t channel, double pulse_v) {
  return "motor " + std::to_string(channel + 1) + " draws no current at " + number(pulse_v) +
         " V: a motor lead is open or the motor is unplugged; check the connector of motor " +
         std::to_string(channel + 1);
}

// Mean |i - offset| of channel c over samples [begin, end) against the share
// of U/R a connected winding draws at least.
bool draws_current(const std::vector<CaptureSample>& samples, const std::array<double, 3>& offsets,
                   std::size_t c, std::size_t begin, std::size_t end, double pulse_v,
                   const model::Parameters& nominal, const CommissioningSettings& settings) {
  double mean_abs = 0.0;
  for (std::size_t k = begin; k < end; ++k) {
    mean_abs += std::fabs(samples[k].current_a[c] - offsets[c]);
  }
  mean_abs /= static_cast<double>(std::max<std::size_t>(1, end - begin));
  return mean_abs > settings.open_lead_fraction * std::fabs(pulse_v) / nominal.motors[c].resistance_ohm;
}

// A capture that ends in a pulse cut short: the drive stopped the run. Its
// own open-circuit check stops a pulse into an open winding within 20 ms,
// before the schedule is complete; the pulse recorded so far says which motor.
// The drive records the tick it stopped in, at 0 V, as well.
std::optional<WiringFinding> open_lead_at_the_end(const std::vector<CaptureSample>& samples,
                                                  const std::array<double, 3>& offsets,
                                                  const model::Parameters& nominal,
                                                  const CommissioningSettings& settings) {
  const double driven_v = 0.5 * settings.pulse_v;
  const auto whole_pulse = static_cast<std::size_t>(std::lround(settings.pulse_s / samples.front().period_s));
  for (std::size_t c = 0; c < 3; ++c) {
    std::size_t end = samples.size();
    while (end > 0 && samples.size() - end < kStopTicks &&
           std::fabs(samples[end - 1].voltage_v[c]) < driven_v) {
      --end;
    }
    if (end == 0 || std::fabs(samples[end - 1].voltage_v[c]) < driven_v) {
      continue;  // channel c was not driven when the capture ended
    }
    std::size_t begin = end - 1;
    while (begin > 0 && std::fabs(samples[begin - 1].voltage_v[c]) >= driven_v) {
      --begin;
    }
    if (end - begin + 1 >= whole_pulse) {
      continue;  // a whole pulse: the schedule's end, not a stop
    }
    const double pulse_v = samples[end - 1].voltage_v[c];
    begin += 2;  // after the electrical rise, as for a whole pulse
    if (begin + kOpenLeadMinTicks <= end &&
        !draws_current(samples, offsets, c, begin, end, pulse_v, nominal, settings)) {
      return WiringFinding{WiringFault::open_lead, c, open_lead_message(c, std::fabs(pulse_v))};
    }
  }
  return std::nullopt;
}

}  // namespace

bool CommissioningReport::has(WiringFault fault, std::size_t channel) const {
  return std::any_of(findings.begin(), findings.end(),
                     [&](const WiringFinding& f) { return f.fault == fault && f.channel == channel; });
}

std::vector<std::array<double, 3>> commissioning_voltages(const CommissioningSettings& settings) {
  const auto pulse = static_cast<std::size_t>(std::lround(settings.pulse_s / settings.period_s));
  const auto rest = static_cast<std::size_t>(std::lround(settings.rest_s / settings.period_s));
  std::vector<std::array<double, 3>> out(2 * kQuietTicks, {0.0, 0.0, 0.0});
  for (std::size_t c = 0; c < 3; ++c) {
    for (double sign : {1.0, -1.0}) {
      std::array<double, 3> u{0.0, 0.0, 0.0};
      u[c] = sign * settings.pulse_v;
      out.insert(out.end(), pulse, u);
      out.insert(out.end(), rest, {0.0, 0.0, 0.0});
    }
  }
  return out;
}

CommissioningReport analyse_commissioning(const Capture& capture, const model::Parameters& nominal,
                                          const CommissioningSettings& settings) {
  const std::vector<CaptureSample> samples = capture.phase(Phase::commissioning);
  if (samples.empty()) {
    throw Refusal("the capture has no commissioning phase");
  }
  const std::array<double, 3> offsets = quiet_offsets(samples, "commissioning");
  const double period = samples.front().period_s;
  CommissioningReport report;
  if (auto open = open_lead_at_the_end(samples, offsets, nominal, settings)) {
    report.findings.push_back(std::move(*open));
    return report;  // the rest of the schedule was not run
  }
  const std::array<Span, 3> spans = find_spans(samples);
  const auto add = [&report](WiringFault fault, std::size_t channel, const std::string& message) {
    report.findings.push_back({fault, channel, message});
  };

  // What the nominal model expects from the same voltages, in counts.
  std::vector<std::array<double, 3>> voltages;
  std::vector<std::array<double, 3>> measured;
  for (const auto& s : samples) {
    voltages.push_back(s.voltage_v);
    measured.push_back({static_cast<double>(s.encoder_increment[0]),
                        static_cast<double>(s.encoder_increment[1]),
                        static_cast<double>(s.encoder_increment[2])});
  }
  IdentifiedModel nominal_model{nominal, {0.0, 0.0, 0.0}};
  const Prediction prediction = predict(nominal_model, voltages, period, false);
  const double counts_per_rad = nominal.encoder_counts_per_wheel_rev() / (2.0 * kPi);
  // Both indexed by sample: sample k holds tick k−1's counts, and the
  // prediction's mean speed at k is over that same tick.
  std::vector<std::array<double, 3>> expected_increments(samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) {
    for (std::size_t j = 0; j < 3; ++j) {
      expected_increments[k][j] = prediction.mean_speed_rad_s[k][j] * period * counts_per_rad;
    }
  }
  const auto e = responses(measured, spans);
  const auto g = responses(expected_increments, spans);

  // Current per channel, over the + pulse after the electrical rise.
  std::array<bool, 3> has_current{};
  for (std::size_t c = 0; c < 3; ++c) {
    const double pulse_v = samples[spans[c].positive_begin].voltage_v[c];  // as applied, whatever was asked
    const std::size_t begin = spans[c].positive_begin + 2;
    // Before negative_begin no voltage on c is negative (find_spans), so 0 V ends the + pulse.
    const std::size_t end = pulse_end(samples, c, begin, spans[c].negative_begin);
    has_current[c] = draws_current(samples, offsets, c, begin, end, pulse_v, nominal, settings);
    if (!has_current[c]) {
      add(WiringFault::open_lead, c, open_lead_message(c, pulse_v));
    }
  }

  // Dead encoders: silent through every channel's pulses while another
  // encoder counted plenty (on the floor every pulse moves the whole body).
  std::array<double, 3> total{};
  for (const auto& m : measured) {
    for (std::size_t j = 0; j < 3; ++j) {
      total[j] += std::fabs(m[j]);
    }
  }
  std::array<bool, 3> dead{};
  const double most = std::max({total[0], total[1], total[2]});
  for (std::size_t j = 0; j < 3; ++j) {
    dead[j] = total[j] < settings.min_counts && most > 10.0 * settings.min_counts;
  }

  // Wheel order: the permutation whose expected response patterns explain the
  // live encoders' responses best, each channel's scaled freely (least squares
  // on the magnitudes): a weak motor may move its own wheel less than a strong
  // one moves it through the body, and the largest response alone misleads.
  const auto unexplained = [&](std::size_t c, std::size_t wheel) {
    double dot = 0.0;
    double measured_norm = 0.0;
    double expected_norm = 0.0;
    for (std::size_t j = 0; j < 3; ++j) {
      if (!dead[j]) {
        dot += std::fabs(e[j][c]) * std::fabs(g[j][wheel]);
        measured_norm += e[j][c] * e[j][c];
        expected_norm += g[j][wheel] * g[j][wheel];
      }
    }
    return measured_norm - dot * dot / std::max(expected_norm, 1e-30);
  };
  std::array<std::size_t, 3> best{0, 1, 2};
  double best_residual = std::numeric_limits<double>::infinity();
  std::array<std::size_t, 3> perm{0, 1, 2};
  do {
    double residual = 0.0;
    for (std::size_t c = 0; c < 3; ++c) {
      if (has_current[c]) {
        residual += unexplained(c, perm[c]);
      }
    }
    if (residual < best_residual * (1.0 - 1e-9)) {
      best_residual = residual;
      best = perm;
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  report.encoder_of_channel = best;
  for (std::size_t c = 0; c < 3; ++c) {
    if (best[c] != c && has_current[c]) {
      const std::size_t other = best[c];
      if (c < other && best[other] == c) {
        add(WiringFault::swapped_motors, c,
            "motors " + std::to_string(c + 1) + " and " + std::to_string(other + 1) +
                " are swapped: channel " + std::to_string(c + 1) + " drives the wheel of encoder " +
                std::to_string(other + 1) + " and channel " + std::to_string(other + 1) +
                " that of encoder " + std::to_string(c + 1) + "; swap the motor cables of channels " +
                std::to_string(c + 1) + " and " + std::to_string(other + 1));
      } else if (best[other] != c) {
        add(WiringFault::swapped_motors, c,
            "channel " + std::to_string(c + 1) + " drives the wheel of encoder " + std::to_string(other + 1) +
                ": plug motor " + std::to_string(other + 1) + "'s cable into channel " +
                std::to_string(other + 1));
      }
    }
  }
  for (std::size_t j = 0; j < 3; ++j) {
    if (dead[j]) {
      add(WiringFault::dead_encoder, j,
          "encoder " + std::to_string(j + 1) +
              " gives no counts although the other encoders saw the robot move: the "
              "encoder is dead or its cable is unplugged; check encoder " +
              std::to_string(j + 1) + "'s connector and supply");
    }
  }

  // Directions: sign(E_jc) = s_j p_c sign(G_j,wheel(c)) wherever both are clear.
  struct Observation {
    std::size_t encoder, channel;
    int sign;
    double weight;
  };
  std::vector<Observation> observations;
  bool coupled = false;
  // A channel whose own wheel's encoder is dead shows its direction only
  // through the body, where the other wheels' friction can reverse the
  // response: its polarity is left for the run after the encoder is fixed.
  std::array<bool, 3> polarity_unknowable{};
  for (std::size_t c = 0; c < 3; ++c) {
    polarity_unknowable[c] = !has_current[c] || dead[best[c]];
  }
  for (std::size_t c = 0; c < 3; ++c) {
    if (polarity_unknowable[c]) {
      continue;
    }
    const std::size_t wheel = best[c];
    for (std::size_t j = 0; j < 3; ++j) {
      const double expected = g[j][wheel];
      if (dead[j] || std::fabs(e[j][c]) < settings.min_counts || std::fabs(expected) < settings.min_counts) {
        continue;
      }
      observations.push_back({j, c, (e[j][c] > 0) == (expected > 0) ? 1 : -1, std::fabs(e[j][c])});
      coupled = coupled || j != wheel;
    }
  }
  // Disagreements weigh by their counts: a wheel dragged through the body
  // against its friction may turn the other way than the frictionless model
  // says, but only a little, while a channel's own wheel answers plainly.
  double best_mismatch = std::numeric_limits<double>::infinity();  // no candidate yet
  int best_faults = std::numeric_limits<int>::max();
  int ties = 0;
  std::array<int, 3> best_s{1, 1, 1};
  std::array<int, 3> best_p{1, 1, 1};
  for (unsigned code = 0; code < 64; ++code) {
    std::array<int, 3> s{};
    std::array<int, 3> p{};
    int faults = 0;
    bool redundant = false;
    for (std::size_t k = 0; k < 3; ++k) {
      s[k] = (code >> k) & 1u ? -1 : 1;
      p[k] = (code >> (k + 3)) & 1u ? -1 : 1;
      // An unknowable sign (dead encoder, no current) stays +1.
      redundant = redundant || (s[k] < 0 && dead[k]) || (p[k] < 0 && polarity_unknowable[k]);
      faults += (s[k] < 0 ? 1 : 0) + (p[k] < 0 ? 1 : 0);
    }
    if (redundant) {
      continue;
    }
    double mismatch = 0.0;
    for (const auto& o : observations) {
      mismatch += s[o.encoder] * p[o.channel] != o.sign ? o.weight : 0.0;
    }
    if (mismatch < best_mismatch || (mismatch == best_mismatch && faults < best_faults)) {
      best_mismatch = mismatch;
      best_faults = faults;
      best_s = s;
      best_p = p;
      ties = 0;
    } else if (mismatch == best_mismatch && faults == best_faults) {
      ++ties;
    }
  }
  report.encoder_direction = best_s;
  report.motor_polarity = best_p;
  if (ties > 0 || (!coupled && best_faults > 0)) {
    add(WiringFault::undecided, 0,
        "motor and encoder directions disagree, but the data cannot say which is reversed" +
            std::string(coupled ? ""
                                : " (no wheel coupling seen: run the check with the robot on the floor)") +
            ": pulse each motor alone and watch whether its wheel turns the way the geometry's wheel "
            "numbering says");
  } else {
    for (std::size_t c = 0; c < 3; ++c) {
      if (best_p[c] < 0) {
        const std::string name = drive_parameter(protocol::ParameterIndex::motor_1_polarity, c);
        add(WiringFault::motor_reversed, c,
            "motor " + std::to_string(c + 1) + " runs backwards: swap its leads or set `" + name + " = -1`" +
                how_to_set(name));
      }
    }
    for (std::size_t j = 0; j < 3; ++j) {
      if (best_s[j] < 0) {
        const std::string name = drive_parameter(protocol::ParameterIndex::encoder_1_direction, j);
        add(WiringFault::encoder_reversed, j,
            "encoder " + std::to_string(j + 1) + " counts backwards: swap its A and B lines or set `" + name +
                " = -1`" + how_to_set(name));
      }
    }
  }

  // Counts per wheel revolution, each encoder from the channel that drives its wheel.
  const double configured = nominal.encoder_counts_per_wheel_rev();
  const double tolerance = settings.speed_constant_tolerance;
  for (std::size_t c = 0; c < 3; ++c) {
    const std::size_t j = best[c];
    if (!has_current[c] || dead[j]) {
      continue;
    }
    const CountsPerRevolution counts = counts_regression(
        samples, offsets[c], c, j, {spans[c].positive_begin, spans[c].negative_begin}, nominal, settings);
    report.counts_per_wheel_rev[j] = counts;
    // A figure too uncertain to be estimated accuses nothing: where a wheel
    // hardly turned, small model errors move it a long way.
    if (!counts.estimated) {
      continue;
    }
    if (counts.value + counts.uncertainty < configured / (1.0 + tolerance) ||
        counts.value - counts.uncertainty > configured / (1.0 - tolerance)) {
      add(WiringFault::counts_mismatch, j,
          "encoder " + std::to_string(j + 1) + " gives " + whole(counts.value) + " ± " +
              whole(counts.uncertainty) + " counts per wheel revolution, the parameter file " +
              whole(configured) + " (more than the data sheet k_e's ±" + number(100.0 * tolerance) +
              " % explains): check encoder_counts_per_motor_rev (about " +
              whole(counts.value * nominal.gear_ratio) + " with this n_1) and n_1");
    }
  }
  return report;
}

}  // namespace kiwi::ident
