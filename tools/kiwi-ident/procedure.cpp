#include "procedure.hpp"

#include <algorithm>
#include <cmath>

namespace kiwi::ident {

namespace {

std::vector<std::array<double, 3>> quiet(std::size_t ticks) {
  return std::vector<std::array<double, 3>>(ticks, {0.0, 0.0, 0.0});
}

std::vector<std::array<double, 3>> with_lead_in(const std::vector<std::array<double, 3>>& v) {
  auto out = quiet(2 * kQuietTicks);
  out.insert(out.end(), v.begin(), v.end());
  return out;
}

}  // namespace

std::vector<PhaseExcitation> procedure_excitations(const model::Parameters& nominal,
                                                   const ProcedureSettings& settings) {
  std::vector<PhaseExcitation> phases;
  CommissioningSettings commissioning = settings.commissioning;
  commissioning.period_s = settings.mechanical_period_s;
  phases.push_back(
      {Phase::commissioning, settings.mechanical_period_s, commissioning_voltages(commissioning), {}});

  // Electrical: slow steps spin the lifted wheels both ways (back-EMF), a
  // PRBS on top excites the electrical time constant; independent per motor.
  {
    const double t = settings.electrical_period_s;
    const auto hold = static_cast<std::size_t>(std::lround(0.08 / t));
    std::vector<std::array<double, 3>> v;
    const std::vector<double> levels{4.0, -4.0, 2.0, -2.0, 5.0, -5.0, 1.0, -1.0};
    std::array<std::vector<double>, 3> steps;
    std::array<std::vector<double>, 3> noise;
    for (std::size_t w = 0; w < 3; ++w) {
      std::vector<double> rotated(levels);
      std::rotate(rotated.begin(), rotated.begin() + static_cast<std::ptrdiff_t>(2 * w), rotated.end());
      steps[w] = voltage_steps(rotated, hold);
      noise[w] =
          prbs(15, 1.5, 2, steps[w].size(), settings.seed * 7919u + static_cast<std::uint32_t>(w) * 104729u);
    }
    for (std::size_t k = 0; k < steps[0].size(); ++k) {
      v.push_back({steps[0][k] + noise[0][k], steps[1][k] + noise[1][k], steps[2][k] + noise[2][k]});
    }
    phases.push_back({Phase::electrical, t, with_lead_in(v), {}});
  }

  // Blocks: speed plateaus at several levels both ways (B_Σ against Coulomb)
  // joined by steps and a chirp (Θ_Σ).
  {
    const double t = settings.mechanical_period_s;
    const auto hold = static_cast<std::size_t>(std::lround(0.25 / t));
    // Reversals only from low speeds: the current stays well under its limit.
    const std::vector<double> levels{3.0, 8.0, 3.0, -3.0, -8.0, -3.0, 5.0, 10.0, 5.0, -5.0, -10.0, -5.0};
    const std::vector<double> sweep =
        chirp(2.5, 0.5, 12.0, t, static_cast<std::size_t>(std::lround(1.5 / t)));
    std::vector<std::array<double, 3>> v;
    const std::vector<double> s = voltage_steps(levels, hold);
    v.reserve(s.size() + sweep.size());
    for (double level : s) {
      v.push_back({level, level, level});
    }
    for (double c : sweep) {
      const double offset = 5.0;  // keeps the wheels turning one way through the sweep
      v.push_back({offset + c, -offset + c, offset - c});
    }
    for (double c : sweep) {
      v.push_back({-5.0 - c, 5.0 - c, -5.0 + c});
    }
    v.insert(v.end(), hold, {0.0, 0.0, 0.0});
    phases.push_back({Phase::blocks, t, with_lead_in(v), {}});
  }

  // Floor: out-and-back motions along and about each axis and mixed ones.
  const auto motion = [&](const std::vector<Eigen::Vector3d>& translations,
                          const std::vector<Eigen::Vector3d>& turns, double translation_s, double turn_s) {
    const double t = settings.mechanical_period_s;
    std::vector<Eigen::Vector3d> twists =
        zero_mean_motion(translations, translation_s, 0.3, t, settings.limits, settings.limit_margin);
    const std::vector<Eigen::Vector3d> more =
        zero_mean_motion(turns, turn_s, 0.3, t, settings.limits, settings.limit_margin);
    twists.insert(twists.end(), more.begin(), more.end());
    twists.insert(twists.begin(), 2 * kQuietTicks, Eigen::Vector3d::Zero());
    PhaseExcitation e{Phase::floor, t,
                      feedforward_voltages(nominal, settings.coulomb_guess_wheel_nm, twists, t,
                                           0.9 * nominal.electronics.bus_voltage_v),
                      wheel_references(nominal, twists, t)};
    return e;
  };
  phases.push_back(
      motion({{1, 0, 0}, {0, 1, 0}, {1, -1, 0}}, {{0, 0, 1}, {0.3, 0, 1}, {0, -0.3, -1}}, 2.0, 1.5));
  PhaseExcitation validation = motion({{1, 1, 0}, {-1, 0.5, 0}}, {{0.2, 0.2, -1}}, 1.8, 1.6);
  validation.phase = Phase::validation;
  phases.push_back(validation);
  return phases;
}

SimulationOutcome simulate_procedure(const SimulatedRobot& robot, const std::vector<PhaseExcitation>& phases,
                                     double pwm_period_s) {
  SimulationOutcome out;
  for (const auto& phase : phases) {
    const bool lifted = phase.phase == Phase::electrical || phase.phase == Phase::blocks;
    model::Parameters truth = robot.truth;
    if (lifted) {
      truth.body.mass_kg = 0.0;  // wheels in the air: no body to move
    }
    const auto decimation = static_cast<int>(std::max(1L, std::lround(phase.period_s / pwm_period_s)));
    hil::DrivetrainPlant plant(truth, phase.period_s / decimation, robot.effects, robot.faults);
    std::array<std::uint16_t, 3> previous = plant.sample().encoder_counts;
    const double counts_per_rad = truth.encoder_counts_per_wheel_rev() / (2.0 * 3.14159265358979323846);
    std::array<double, 3> angle_rad{};
    std::array<double, 3> mean_current{};
    for (std::size_t w = 0; w < 3; ++w) {
      mean_current[w] = plant.sample().motor_current_a[w];
    }
    for (std::size_t k = 0; k < phase.voltage_v.size(); ++k) {
      const hil::SensorSample sensed = plant.sample();
      std::array<double, 3> speed_rad_s{};
      for (std::size_t w = 0; w < 3; ++w) {
        const auto increment =
            static_cast<std::int16_t>(static_cast<std::uint16_t>(sensed.encoder_counts[w] - previous[w]));
        angle_rad[w] += increment / counts_per_rad;
        speed_rad_s[w] = increment / counts_per_rad / phase.period_s;
      }
      const std::array<double, 3> demand =
          phase.tracked.empty()
              ? phase.voltage_v[k]
              : tracking_voltage(phase.voltage_v[k], phase.tracked[k], angle_rad, speed_rad_s,
                                 TrackingGains{}, 0.9 * truth.electronics.bus_voltage_v);
      CaptureSample s;
      s.phase = phase.phase;
      s.period_s = phase.period_s;
      hil::ActuatorCommand command;
      command.mode = hal::BridgeMode::drive;
      for (std::size_t w = 0; w < 3; ++w) {
        s.current_a[w] = mean_current[w];
        s.encoder_increment[w] =
            static_cast<std::int16_t>(static_cast<std::uint16_t>(sensed.encoder_counts[w] - previous[w]));
        // The drive applies duty = demand / measured bus voltage, in whole PWM counts, and records it.
        double duty = std::clamp(demand[w] / static_cast<double>(sensed.bus_voltage_v), -1.0, 1.0);
        if (robot.effects.pwm_quantisation) {
          const double steps = static_cast<double>(robot.effects.pwm_steps);
          duty = std::round(duty * steps) / steps;
        }
        command.duty[w] = static_cast<float>(duty);
        s.voltage_v[w] = static_cast<double>(command.duty[w]) * static_cast<double>(sensed.bus_voltage_v);
      }
      previous = sensed.encoder_counts;
      out.capture.samples.push_back(s);
      mean_current = {0.0, 0.0, 0.0};
      for (int m = 0; m < decimation; ++m) {
        plant.step(command);
        const hil::SensorSample sub = plant.sample();
        for (std::size_t w = 0; w < 3; ++w) {
          mean_current[w] += static_cast<double>(sub.motor_current_a[w]) / decimation;
        }
      }
      if (!lifted) {
        const double distance = std::hypot(plant.pose().x_m, plant.pose().y_m);
        out.floor_extent.max_distance_m = std::max(out.floor_extent.max_distance_m, distance);
        out.floor_extent.max_heading_rad =
            std::max(out.floor_extent.max_heading_rad, std::fabs(plant.pose().heading_rad));
      }
    }
    out.peak_current_a = std::max(out.peak_current_a, plant.peak_current_a());
    out.motion_time_s += phase.period_s * static_cast<double>(phase.voltage_v.size());
  }
  return out;
}

}  // namespace kiwi::ident

namespace kiwi::ident {

model::Parameters perturbed_parameters(const model::Parameters& base, std::uint32_t seed) {
  std::uint32_t state = seed == 0 ? 0x9E3779B9u : seed;
  const auto factor = [&state] {
    // xorshift32: the same sequence on every platform.
    state ^= state << 13;
    state ^= state >> 17;
    state ^= state << 5;
    const double u = static_cast<double>(state) / 4294967296.0;  // [0, 1)
    const double size = 0.2 + 0.2 * (2.0 * u - std::floor(2.0 * u));
    return u < 0.5 ? 1.0 - size : 1.0 + size;
  };
  model::Parameters p = base;
  for (auto& m : p.motors) {
    m.resistance_ohm *= factor();
    m.inductance_h *= factor();
    // A real motor's k_t equals its k_e in SI units (Table A1 rounds them apart).
    m.speed_constant_v_s_per_rad *= factor();
    m.torque_constant_nm_per_a = m.speed_constant_v_s_per_rad;
    m.resultant_inertia_kg_m2 *= factor();
    m.resultant_damping_nm_s_per_rad *= factor();
  }
  p.body.mass_kg *= factor();
  p.body.radius_m *= factor();
  return p;
}

}  // namespace kiwi::ident
