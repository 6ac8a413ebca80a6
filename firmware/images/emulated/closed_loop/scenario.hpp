// The scripted closed-loop run shared by the emulated targets and the host
// reference: the full drive application (state machine, protocol codec,
// observer + controller, saturation, safety) on a SimulatedBoard, driven over
// simulated CAN like a host would (CiA 402 enable sequence, then twist commands
// at 100 Hz), for kDurationS at 20 kHz. It reports through a Console:
//   trace ...   sampled trajectory (compared with the host's, see compare_trajectory.py)
//   result ...  what the run ended with (compared too)
//   instructions ...  per-tick counts (target only: the host's clock is not an instruction counter)
#pragma once

#include <cstdint>

#include "closed_loop/simulated_board.hpp"
#include "kiwi/firmware/drive_application.hpp"
#include "kiwi/firmware/text_buffer.hpp"
#include "kiwi/model/builtin_parameters.hpp"
#include "kiwi/protocol/codec.hpp"

namespace kiwi::closed_loop {

inline constexpr std::uint32_t kTickPeriodUs = 50;        // 20 kHz
inline constexpr std::uint32_t kTicks = 48'000;           // 2.4 simulated seconds
inline constexpr std::uint32_t kTraceEveryTicks = 200;    // a trace line every 10 ms
inline constexpr std::uint32_t kCommandEveryTicks = 200;  // twist commands at 100 Hz
inline constexpr std::uint8_t kNodeId = protocol::kDefaultNodeId;
// The drive board's budget: one 20 kHz period on the G474's 170 MHz core.
inline constexpr std::uint32_t kBudgetCycles = 170'000'000 / 20'000;

// The motion script: twist (xi_dot m/s, eta_dot m/s, omega rad/s) from a tick on.
struct ScriptStep {
  std::uint32_t from_tick;
  float xi_dot_m_s;
  float eta_dot_m_s;
  float omega_rad_s;
};
inline constexpr ScriptStep kScript[] = {
    {0, 0.0F, 0.0F, 0.0F},       {1'000, 0.40F, 0.0F, 0.0F}, {12'000, 0.20F, 0.30F, 1.0F},
    {24'000, 0.0F, 0.0F, -2.0F}, {36'000, 0.0F, 0.0F, 0.0F},
};

// The robot: model/params/ethon-realistic.csv, built in (the target has no
// file system). host_tests/boards checks it equals the file.
inline model::Parameters scenario_parameters() {
  return model::ethon_realistic_parameters();
}

// The application's configuration for this run: every check on, as on a board.
inline firmware::AppConfig configuration(std::uint32_t cycles_per_us) {
  return firmware::app_config_from(scenario_parameters(), {kTickPeriodUs, cycles_per_us, 100});
}

// The plant's effects: everything deterministic (the noise generator is seeded),
// so host and target see the same plant.
inline control::PlantEffects plant_effects() {
  control::PlantEffects effects;
  effects.rotating_frame = true;
  effects.pwm_quantisation = true;
  effects.pwm_steps = 4250;  // TIM1 ARR at 170 MHz, 20 kHz centre-aligned
  effects.bus_sag = true;
  effects.encoder_quantisation = true;
  effects.current_noise = true;
  effects.friction = true;
  return effects;
}

// Instruction (or cycle) statistics of one measured section.
struct SectionStats {
  std::uint64_t total = 0;
  std::uint32_t worst = 0;
  std::uint32_t worst_tick = 0;
  std::uint32_t samples = 0;

  void add(std::uint32_t value, std::uint32_t tick) {
    total += value;
    ++samples;
    if (value > worst) {
      worst = value;
      worst_tick = tick;
    }
  }
  [[nodiscard]] std::uint64_t mean() const { return samples == 0 ? 0 : (total + samples / 2) / samples; }
};

// Cost of one clock read, as seen between two reads (the mean of many pairs:
// the mps2 counter ticks every 40 instructions). Subtracted from every
// measured section, and once more for every read nested in one.
inline std::uint32_t clock_read_cost(const hal::MonotonicClock& clock) {
  constexpr std::uint32_t kPairs = 1024;
  std::uint64_t total = 0;
  for (std::uint32_t k = 0; k < kPairs; ++k) {
    const std::uint32_t first = clock.cycle_count();
    total += clock.cycle_count() - first;
  }
  return static_cast<std::uint32_t>((total + kPairs / 2) / kPairs);
}

inline std::uint32_t net(std::uint32_t measured, std::uint32_t reads_cost) {
  return measured > reads_cost ? measured - reads_cost : 0U;
}

// Controllers whose step is observe(in) then control(), so the two halves can
// be counted apart.
template <typename C>
concept SplitTick = requires(C& c, const typename C::Input& in) {
  c.observe(in);
  c.control();
};

// Controllers that count their own integer halves (the fixed-point adapter).
template <typename C>
concept CountsCore = requires(const C& c) {
  c.last_observe_core();
  c.last_control_core();
};

// Wraps a controller and counts the instructions of each step(): observer
// and controller halves (three clock reads per step).
template <typename Controller>
class MeasuredController {
  static_assert(SplitTick<Controller>, "the controller needs observe(in) and control()");

 public:
  using Input = typename Controller::Input;
  using Output = typename Controller::Output;
  static constexpr std::uint32_t kClockReadsPerStep = 3;
  static constexpr bool kOutputsAlwaysFinite = control::FiniteOutputs<Controller>;

  MeasuredController(Controller& inner, const hal::MonotonicClock& clock, std::uint32_t read_cost)
      : inner_(inner), clock_(clock), read_cost_(read_cost) {}

  void reset() { inner_.reset(); }
  template <typename Twist>
  void set_twist_command(const Twist& twist) {
    inner_.set_twist_command(twist);
  }
  void set_radians_per_count(float radians_per_count) requires control::TakesEncoderCounts<Controller> {
    inner_.set_radians_per_count(radians_per_count);
  }
  Output step(const Input& in) {
    const std::uint32_t start = clock_.cycle_count();
    inner_.observe(in);
    const std::uint32_t observed = clock_.cycle_count();
    Output out = inner_.control();
    const std::uint32_t controlled = clock_.cycle_count();
    std::uint32_t nested = 0;
    if constexpr (CountsCore<Controller>) {
      nested = read_cost_ * Controller::kClockReadsPerStep / 2;  // two reads in each half
    }
    last_observe_ = net(observed - start, read_cost_ + nested);
    last_control_ = net(controlled - observed, read_cost_ + nested);
    ++steps_;
    return out;
  }
  [[nodiscard]] std::uint32_t last_observe() const { return last_observe_; }
  [[nodiscard]] std::uint32_t last_control() const { return last_control_; }
  [[nodiscard]] std::uint32_t steps() const { return steps_; }

 private:
  Controller& inner_;
  const hal::MonotonicClock& clock_;
  std::uint32_t read_cost_;
  std::uint32_t last_observe_ = 0;
  std::uint32_t last_control_ = 0;
  std::uint32_t steps_ = 0;
};

struct RunResult {
  bool passed = false;
  std::uint32_t clock_read_cost = 0;
  SectionStats whole_tick;     // DriveApplication::on_tick (ticks that ran the controller): sensors,
                               // observer, controller, saturation, safety, outputs
  SectionStats observer;       // the controller's observe(in)
  SectionStats controller;     // the controller's control()
  SectionStats step;           // both, in one tick
  SectionStats observer_core;  // fixed point: the integer halves without the float conversions
  SectionStats controller_core;
  SectionStats can_poll;
  std::uint32_t ticks_over_budget = 0;  // whole ticks above kBudgetCycles instructions
  std::uint32_t heartbeats = 0;
};

using Line = firmware::TextBuffer<240>;

inline void write_line(hal::Console& console, const Line& line) {
  console.write(line.c_str(), line.size());
}

template <typename Frame>
inline hal::CanFrame frame_of(const Frame& message) {
  hal::CanFrame frame;
  protocol::encode(message, kNodeId, frame);
  return frame;
}

// Runs the script with `controller` inside the drive application; `clock`
// (the target's instruction counter) measures, the application runs on
// simulated time with cycles_per_us.
template <typename Controller>
RunResult run(Controller& controller, const hal::MonotonicClock& clock, std::uint32_t cycles_per_us,
              hal::Console& console) {
  const model::Parameters parameters = scenario_parameters();
  control::PlantSimulator<float> plant(parameters, static_cast<double>(kTickPeriodUs) * 1e-6,
                                       plant_effects());
  SimulatedBoard simulated(plant, kTickPeriodUs, cycles_per_us, console);
  RunResult result;
  result.clock_read_cost = clock_read_cost(clock);
  const std::uint32_t read_cost = result.clock_read_cost;
  MeasuredController<Controller> measured(controller, clock, read_cost);
  // Reads inside a stepping tick that are measurement, not firmware.
  std::uint32_t nested_reads = MeasuredController<Controller>::kClockReadsPerStep;
  if constexpr (CountsCore<Controller>) {
    nested_reads += Controller::kClockReadsPerStep;
  }

  const firmware::AppConfig config = configuration(cycles_per_us);
  const hal::Board board = simulated.board();
  firmware::DriveApplication<MeasuredController<Controller>, SimulatedBoard::TickParts> app(
      board, simulated.tick_parts(), measured, config);
  app.begin();

  std::uint8_t alive = 0;
  std::size_t script_index = 0;
  bool saw_fault = false;
  std::uint16_t fault_bits = 0;
  std::uint32_t enabled_at_tick = 0;
  for (std::uint32_t tick = 0; tick < kTicks; ++tick) {
    // The host side: enable sequence, then the twist of the script at 100 Hz.
    protocol::StateCommand command;
    command.mode = static_cast<std::uint8_t>(protocol::DriveMode::twist);
    if (tick == 10 || tick == 20 || tick == 30) {
      command.command =
          static_cast<std::uint8_t>(tick == 10   ? protocol::StateCommandCode::shutdown
                                    : tick == 20 ? protocol::StateCommandCode::switch_on
                                                 : protocol::StateCommandCode::enable_operation);
      simulated.deliver(frame_of(command));
    }
    while (script_index + 1 < sizeof kScript / sizeof kScript[0] &&
           tick >= kScript[script_index + 1].from_tick) {
      ++script_index;
    }
    if (tick >= 40 && tick % kCommandEveryTicks == 40 % kCommandEveryTicks) {
      protocol::TwistCommand twist;
      twist.xi_dot_m_s = kScript[script_index].xi_dot_m_s;
      twist.eta_dot_m_s = kScript[script_index].eta_dot_m_s;
      twist.omega_rad_s = kScript[script_index].omega_rad_s;
      twist.alive_counter = ++alive;
      simulated.deliver(frame_of(twist));
    }

    // CAN in and out, outside the measured tick (on silicon: the main loop).
    const std::uint32_t poll_start = clock.cycle_count();
    app.poll_can();
    result.can_poll.add(net(clock.cycle_count() - poll_start, read_cost), tick);
    hal::CanFrame sent;
    while (simulated.take_sent(sent)) {
      protocol::Heartbeat heartbeat;
      if (protocol::decode(sent, heartbeat) == protocol::DecodeStatus::ok) {
        ++result.heartbeats;
      }
    }

    // The control tick, then one PWM period of the plant.
    const std::uint32_t steps_before = measured.steps();
    const std::uint32_t tick_start = clock.cycle_count();
    app.on_tick();
    const std::uint32_t tick_instructions = clock.cycle_count() - tick_start;
    if (measured.steps() != steps_before) {
      const std::uint32_t whole = net(tick_instructions, read_cost * (1 + nested_reads));
      result.whole_tick.add(whole, tick);
      result.ticks_over_budget += whole > kBudgetCycles ? 1U : 0U;
      result.observer.add(measured.last_observe(), tick);
      result.controller.add(measured.last_control(), tick);
      result.step.add(measured.last_observe() + measured.last_control(), tick);
      if constexpr (CountsCore<Controller>) {
        result.observer_core.add(net(controller.last_observe_core(), read_cost), tick);
        result.controller_core.add(net(controller.last_control_core(), read_cost), tick);
      }
    }
    simulated.advance_plant();
    app.run_background();  // the main loop's odometry, outside the tick and the CAN poll

    if (app.state() == protocol::DriveState::operation_enabled && enabled_at_tick == 0) {
      enabled_at_tick = tick;
    }
    if (app.faults() != 0) {
      saw_fault = true;
      fault_bits = static_cast<std::uint16_t>(fault_bits | app.faults());
    }
    if (tick % kTraceEveryTicks == 0) {
      Line line;
      line.text("trace ").unsigned_integer(tick).text(" ").unsigned_integer(
          static_cast<unsigned>(app.state()));
      const auto speed = plant.wheel_speed_rad_s();
      const auto current = plant.current_a();
      const auto& voltage = app.tick().report().applied_voltage_v;
      const auto twist = plant.body_twist();
      for (int w = 0; w < 3; ++w) {
        line.text(" ").fixed(static_cast<double>(speed(w)), 5);
      }
      for (int w = 0; w < 3; ++w) {
        line.text(" ").fixed(static_cast<double>(current(w)), 5);
      }
      for (int w = 0; w < 3; ++w) {
        line.text(" ").fixed(static_cast<double>(voltage(w)), 5);
      }
      for (int k = 0; k < 3; ++k) {
        line.text(" ").fixed(static_cast<double>(twist(k)), 6);
      }
      write_line(console, line.text("\n"));
    }
  }

  const bool enabled_throughout =
      app.state() == protocol::DriveState::operation_enabled && enabled_at_tick > 0;
  const bool clean = !saw_fault && app.bad_input().total() == 0 && simulated.frames_dropped() == 0;
  const bool watchdog_fed = simulated.watchdog_kicks() == kTicks;
  result.passed = enabled_throughout && clean && watchdog_fed && result.heartbeats > 0;

  Line line;
  line.text("result ticks ")
      .unsigned_integer(kTicks)
      .text(" state ")
      .unsigned_integer(static_cast<unsigned>(app.state()));
  line.text(" enabled_at ").unsigned_integer(enabled_at_tick).text(" faults ").unsigned_integer(fault_bits);
  line.text(" bad_input ").unsigned_integer(app.bad_input().total()).text(" dropped ");
  line.unsigned_integer(simulated.frames_dropped())
      .text(" kicks ")
      .unsigned_integer(simulated.watchdog_kicks());
  line.text(" heartbeats ")
      .unsigned_integer(result.heartbeats)
      .text(" steps ")
      .unsigned_integer(measured.steps());
  write_line(console, line.text("\n"));
  return result;
}

}  // namespace kiwi::closed_loop
