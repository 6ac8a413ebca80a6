// kiwi-plant: the drivetrain simulator as its own process for HIL.
//
//   kiwi-plant --can IFACE [--params FILE] [--node-id N] [--rate-hz 1000]
//              [--mode lockstep|realtime] [--duration-s S] [--retransmit-ms 1000]
//              [--wall-limit-s S] [--pace FACTOR] [--csv FILE] [--seed N] [--coulomb NM] [--ideal]
//              [--drop-answer-at STEP]
//              [misbehaviour options: wiring faults, asymmetric wheels; misbehaviour.hpp]
//
// lockstep (default): one exchange per control period, simulated time advances
//   one period per exchange (docs/hil.md). Stalls cost wall time only.
// realtime: steps on a timerfd at the rate; an answer that misses its period
//   is counted as a missed deadline and the previous duties are held.
// --pace: lock-step runs at most FACTOR times real time (default 1, so a
//   commander sending at wall-clock rates sees simulated time pass no faster
//   than its own); 0 runs as fast as the drive answers.
// --ideal: the linear model only (no friction, PWM steps, bus sag, sensor noise).
// --coulomb NM: the realistic plant with this Coulomb friction at every wheel.
// --drop-answer-at: ignore the drive's answer to that step, as if the bus had
//   lost it (the retransmit recovers it; a test of the link, repeatable).
// SIGUSR1 lifts the robot (wheels in the air, no body), SIGUSR2 sets it down.
// Runs until --duration-s of simulated time, --wall-limit-s of wall time since
// the first exchange (load tests: "as many exchanges as fit in 2 minutes"), or
// SIGINT/SIGTERM; then prints a
// summary (exchanges, wall-clock rate, round-trip latency, link counters).
// Exit status 0 unless the link saw an out-of-order answer or the run could
// not complete.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "command_line.hpp"
#include "drivetrain_plant.hpp"
#include "kiwi/board/host_clock.hpp"
#include "kiwi/board/host_tick.hpp"
#include "kiwi/board/lockstep_timing.hpp"
#include "kiwi/board/socket_can.hpp"
#include "kiwi/model/builtin_parameters.hpp"
#include "kiwi/model/parameter_file.hpp"
#include "misbehaviour.hpp"
#include "plant_link.hpp"

namespace {

volatile sig_atomic_t g_stop = 0;
// SIGUSR1 lifts the robot (wheels in the air), SIGUSR2 sets it down: what a
// user does by hand between the procedure's phases (docs/identification.md).
volatile sig_atomic_t g_lift_request = 0;  // 0 none, 1 lift, 2 set down
void on_lift_signal(int signal) {
  g_lift_request = signal == SIGUSR1 ? 1 : 2;
}
void on_signal(int /*signal*/) {
  g_stop = 1;
}

struct Options {
  std::string interface_name = "vcan0";
  std::string params_path;
  std::string csv_path;
  unsigned node_id = 1;
  double rate_hz = 1000.0;
  bool realtime = false;
  double duration_s = 0.0;    // 0: until signalled
  double wall_limit_s = 0.0;  // 0: no limit; else stop after this much wall time of exchanges
  // Of time awake (a stall of the machine does not count): a retransmit means
  // a lost frame, and it comes before the drive's sample timeout.
  unsigned retransmit_ms = kiwi::board::lockstep::kPlantRetransmitMs;
  std::vector<std::uint64_t> drop_answer_at;  // steps whose answer is ignored
  unsigned seed = 1;
  bool ideal = false;
  double coulomb_nm = -1.0;  // < 0: the realistic effects' own
  double pace = 1.0;         // at most this many times real time; 0: as fast as the drive answers
  kiwi::hil::Misbehaviour misbehaviour;
};

[[noreturn]] void usage(const std::string& problem) {
  if (!problem.empty()) {
    std::fprintf(stderr, "kiwi-plant: %s\n", problem.c_str());
  }
  std::fprintf(stderr,
               "usage: kiwi-plant --can IFACE [--params FILE] [--node-id N] [--rate-hz HZ]\n"
               "                  [--mode lockstep|realtime] [--duration-s S] [--retransmit-ms MS]\n"
               "                  [--wall-limit-s S] [--pace FACTOR] [--csv FILE] [--seed N] [--coulomb NM] "
               "[--ideal]\n"
               "%s",
               kiwi::hil::kMisbehaviourUsage);
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options options;
  std::string mode = "lockstep";
  CLI::App app{"kiwi-plant: the simulated drivetrain of a kiwidrive on a SocketCAN bus", "kiwi-plant"};
  app.add_option("--can", options.interface_name, "SocketCAN interface")->option_text("IFACE");
  app.add_option("--params", options.params_path, "parameter file (default: Ethon, paper)")
      ->option_text("FILE");
  app.add_option("--csv", options.csv_path, "record the true motion")->option_text("FILE");
  app.add_option("--node-id", options.node_id, "the drive's node id (0..15)")->option_text("N");
  app.add_option("--rate-hz", options.rate_hz, "sample rate (10..20000)")->option_text("HZ");
  app.add_option("--mode", mode, "lock-step with the drive or real time")->option_text("lockstep|realtime");
  app.add_option("--duration-s", options.duration_s, "simulated time to run")
      ->option_text("S")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--wall-limit-s", options.wall_limit_s, "wall-clock time to run")
      ->option_text("S")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--retransmit-ms", options.retransmit_ms, "lock-step retransmit timeout")->option_text("MS");
  app.add_option("--drop-answer-at", options.drop_answer_at, "ignore the answer to this step, as if lost")
      ->option_text("STEP");
  app.add_option("--pace", options.pace, "at most this many times real time; 0: as fast as the drive answers")
      ->option_text("FACTOR")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--seed", options.seed, "sensor noise seed")->option_text("N");
  auto* ideal = app.add_flag("--ideal", options.ideal,
                             "the linear model only (no friction, PWM steps, bus sag, sensor noise)");
  app.add_option("--coulomb", options.coulomb_nm,
                 "Coulomb friction at every wheel [N*m] (default: the realistic effects' own)")
      ->option_text("NM")
      ->check(CLI::NonNegativeNumber)
      ->excludes(ideal);
  // Misbehaviour (misbehaviour.hpp): each option may repeat; its parser checks the values.
  const char* const misbehaviour_options[] = {"--reverse-motor", "--reverse-encoder", "--swap-motors",
                                              "--dead-encoder",  "--open-lead",       "--wheel-param",
                                              "--wheel-grip"};
  std::vector<std::vector<std::string>> misbehaviour_values(std::size(misbehaviour_options));
  for (std::size_t k = 0; k < std::size(misbehaviour_options); ++k) {
    app.add_option(misbehaviour_options[k], misbehaviour_values[k], "a wiring fault or wheel override")
        ->option_text("VALUE");
  }
  kiwi::tools::parse_or_exit(app, argc, argv, usage);
  for (std::size_t k = 0; k < std::size(misbehaviour_options); ++k) {
    for (const std::string& value : misbehaviour_values[k]) {
      try {
        kiwi::hil::parse_misbehaviour_option(misbehaviour_options[k], value, options.misbehaviour);
      } catch (const std::invalid_argument& error) {
        usage(error.what());
      }
    }
  }
  if (options.node_id > 15) {
    usage("--node-id must be 0..15");
  }
  if (options.rate_hz < 10.0 || options.rate_hz > 20000.0) {
    usage("--rate-hz must be 10..20000");
  }
  if (mode == "lockstep") {
    options.realtime = false;
  } else if (mode == "realtime") {
    options.realtime = true;
  } else {
    usage("--mode is lockstep or realtime");
  }
  if (options.retransmit_ms == 0) {
    usage("--retransmit-ms must be at least 1");
  }
  return options;
}

class TruthRecorder {
 public:
  explicit TruthRecorder(const std::string& path) {
    if (!path.empty()) {
      file_ = std::fopen(path.c_str(), "w");
      if (file_ == nullptr) {
        std::fprintf(stderr, "kiwi-plant: %s: %s\n", path.c_str(), std::strerror(errno));
        std::exit(1);
      }
      std::fprintf(file_,
                   "t_s,x_m,y_m,heading_rad,xi_m_s,eta_m_s,omega_rad_s,current_1_a,current_2_a,current_3_a,"
                   "voltage_1_v,voltage_2_v,voltage_3_v\n");
    }
  }
  ~TruthRecorder() {
    if (file_ != nullptr) {
      std::fclose(file_);
    }
  }
  TruthRecorder(const TruthRecorder&) = delete;
  TruthRecorder& operator=(const TruthRecorder&) = delete;

  void record(const kiwi::hil::DrivetrainPlant& plant) {
    if (file_ == nullptr) {
      return;
    }
    const auto twist = plant.body_twist();
    const auto current = plant.motor_current_a();
    const auto voltage = plant.motor_voltage_v();
    std::fprintf(file_, "%.4f,%.5f,%.5f,%.5f,%.4f,%.4f,%.4f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f\n", plant.time_s(),
                 plant.pose().x_m, plant.pose().y_m, plant.pose().heading_rad, twist(0), twist(1), twist(2),
                 current(0), current(1), current(2), voltage(0), voltage(1), voltage(2));
    std::fflush(file_);  // readable while the run goes on (kiwi-ctl --truth)
  }

 private:
  std::FILE* file_ = nullptr;
};

int run_main(int argc, char** argv) {
  const Options options = parse(argc, argv);
  kiwi::model::Parameters parameters = kiwi::model::ethon_paper_parameters();
  if (!options.params_path.empty()) {
    try {
      parameters = kiwi::model::load_parameters(options.params_path);
    } catch (const std::exception& error) {
      std::fprintf(stderr, "kiwi-plant: %s\n", error.what());
      return 2;
    }
  }
  parameters = kiwi::hil::apply_overrides(parameters, options.misbehaviour.overrides);
  struct sigaction action {};
  action.sa_handler = on_signal;
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);
  struct sigaction lift_action {};
  lift_action.sa_handler = on_lift_signal;
  ::sigaction(SIGUSR1, &lift_action, nullptr);
  ::sigaction(SIGUSR2, &lift_action, nullptr);

  kiwi::board::SocketCan bus;
  if (!bus.open(options.interface_name.c_str())) {
    std::fprintf(stderr, "kiwi-plant: %s\n", bus.error());
    return 1;
  }
  const double period_s = 1.0 / options.rate_hz;
  const auto period_us = static_cast<std::uint32_t>(std::lround(period_s * 1e6));
  const auto steps_wanted = static_cast<std::uint64_t>(std::llround(options.duration_s * options.rate_hz));
  kiwi::board::HostClock wall;
  kiwi::hil::PlantLink link{bus, static_cast<std::uint8_t>(options.node_id), wall};
  link.reserve_round_trips(steps_wanted > 0 ? steps_wanted : 600'000);
  const kiwi::control::PlantEffects effects =
      kiwi::hil::with_grip(kiwi::hil::chosen_effects(options.ideal, options.seed, options.coulomb_nm),
                           options.misbehaviour, parameters);
  kiwi::hil::DrivetrainPlant plant{parameters, period_s, effects, options.misbehaviour.faults};
  TruthRecorder truth{options.csv_path};
  const std::uint64_t record_every =
      std::max<std::uint64_t>(1, static_cast<std::uint64_t>(options.rate_hz / 100.0));

  std::printf("kiwi-plant: %s node %u, %s at %.0f Hz, %s, %s plant, %s\n", options.interface_name.c_str(),
              options.node_id, options.realtime ? "real-time" : "lock-step", options.rate_hz,
              options.realtime
                  ? "paced by a timerfd"
                  : (options.pace > 0 ? "paced to " + std::to_string(options.pace) + "x real time"
                                      : std::string("unpaced"))
                        .c_str(),
              options.ideal ? "ideal" : "realistic",
              options.duration_s > 0 ? (std::to_string(options.duration_s) + " s simulated").c_str()
                                     : "until stopped");
  if (const std::string misbehaviour = kiwi::hil::describe(options.misbehaviour); !misbehaviour.empty()) {
    std::printf("kiwi-plant: misbehaving: %s\n", misbehaviour.c_str());
  }
  std::fflush(stdout);

  kiwi::hil::ActuatorCommand command;  // coast until the drive says otherwise
  std::uint64_t steps = 0;
  std::uint64_t missed_deadlines = 0;
  bool waiting_reported = false;
  const std::uint64_t start_us = wall.now_us();
  std::uint64_t first_exchange_us = 0;
  std::uint64_t next_due_us = 0;

  class StepHandler final : public kiwi::hal::TickHandler {
   public:
    void on_tick() override { due = true; }
    bool due = false;
  } step_handler;
  kiwi::board::TimerfdTickSource timer;
  if (options.realtime) {
    timer.start(period_us, step_handler);
  }

  const auto wall_limit_us = static_cast<std::uint64_t>(options.wall_limit_s * 1e6);
  const auto wall_limit_reached = [&] {
    return wall_limit_us > 0 && first_exchange_us != 0 && wall.now_us() - first_exchange_us >= wall_limit_us;
  };
  while (g_stop == 0 && (steps_wanted == 0 || steps < steps_wanted) && !wall_limit_reached()) {
    if (g_lift_request != 0) {
      plant.set_lifted(g_lift_request == 1);
      g_lift_request = 0;
      std::printf("kiwi-plant: robot %s at %.3f s\n",
                  plant.lifted() ? "lifted (wheels in the air)" : "on the floor", plant.time_s());
      std::fflush(stdout);
    }
    if (options.realtime) {
      timer.service(true);
      if (steps > 0 && !link.take_answer(command)) {
        ++missed_deadlines;  // hold the previous duties, as a real plant would
      }
      plant.step(command);
      ++steps;
      link.publish(plant.sample());
    } else {
      // Before the drive is up there is nobody to answer: keep offering the
      // first sample (give up after three retransmit periods, then try again).
      if (std::find(options.drop_answer_at.begin(), options.drop_answer_at.end(), steps) !=
          options.drop_answer_at.end()) {
        link.drop_next_answer();
      }
      if (!link.exchange(plant.sample(), command, options.retransmit_ms * 1000U,
                         static_cast<std::uint64_t>(options.retransmit_ms) * 3000U)) {
        if (!waiting_reported) {
          std::printf("kiwi-plant: waiting for the drive (no HilActuator on node %u)\n", options.node_id);
          std::fflush(stdout);
          waiting_reported = true;
        }
        continue;
      }
      if (steps == 0) {
        first_exchange_us = wall.now_us();
      }
      plant.step(command);
      ++steps;
      if (options.pace > 0.0) {
        // Each step takes at least period / pace of wall time, and a late step
        // is not made up by sprinting afterwards: simulated time never passes
        // faster than (paced) wall time, so a commander's command gaps in wall
        // time are never longer in simulated time (the drive's timeout).
        const std::uint64_t now_us = wall.now_us();
        next_due_us = std::max(next_due_us, now_us);
        if (next_due_us > now_us) {
          ::usleep(static_cast<useconds_t>(next_due_us - now_us));
        }
        next_due_us += static_cast<std::uint64_t>(period_s / options.pace * 1e6);
      }
    }
    if (steps % record_every == 0) {
      truth.record(plant);
    }
  }
  const std::uint64_t end_us = wall.now_us();
  const double wall_s =
      static_cast<double>(end_us - (first_exchange_us != 0 ? first_exchange_us : start_us)) * 1e-6;
  const auto& stats = link.statistics();
  const auto latency = kiwi::hil::summarize(link.round_trips_us());
  std::printf(
      "kiwi-plant: %llu steps = %.3f s simulated in %.3f s wall (%.0f exchanges/s, %.2fx real time)\n",
      static_cast<unsigned long long>(steps), plant.time_s(), wall_s,
      wall_s > 0 ? static_cast<double>(stats.exchanges) / wall_s : 0.0,
      wall_s > 0 ? plant.time_s() / wall_s : 0.0);
  std::printf("kiwi-plant: round trip median %u us, p99 %u us, max %u us over %zu exchanges\n",
              latency.median_us, latency.p99_us, latency.max_us, latency.count);
  std::printf(
      "kiwi-plant: link exchanges %llu, retransmits %llu, late duplicates %llu, out of order %llu, "
      "undecodable %llu, send failures %llu, answers dropped on request %llu\n",
      static_cast<unsigned long long>(stats.exchanges), static_cast<unsigned long long>(stats.retransmits),
      static_cast<unsigned long long>(stats.late_duplicates),
      static_cast<unsigned long long>(stats.out_of_order), static_cast<unsigned long long>(stats.undecodable),
      static_cast<unsigned long long>(stats.send_failures),
      static_cast<unsigned long long>(stats.answers_dropped));
  if (options.realtime) {
    std::printf(
        "kiwi-plant: real-time missed deadlines %llu (answer not in by the next period), late timer wake-ups "
        "%llu\n",
        static_cast<unsigned long long>(missed_deadlines),
        static_cast<unsigned long long>(timer.missed_ticks()));
  }
  std::printf("kiwi-plant: true pose x %.3f m, y %.3f m, heading %.3f rad; peak motor current %.2f A\n",
              plant.pose().x_m, plant.pose().y_m, plant.pose().heading_rad, plant.peak_current_a());
  const bool complete = steps_wanted == 0 || steps == steps_wanted;
  return complete && stats.out_of_order == 0 ? 0 : 1;
}

}  // namespace

// Anything the parsers or the libraries throw past run_main ends the program
// with its message, not with std::terminate.
int main(int argc, char** argv) {
  return kiwi::tools::run_reporting_errors("kiwi-plant", run_main, argc, argv, 1);
}
