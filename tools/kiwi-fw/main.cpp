// kiwi-fw: the drive application (firmware/app) as a Linux process.
//
//   kiwi-fw --can IFACE --plant sim|hil [--params FILE] [--controller mimo|pi]
//           [--rate-hz 1000] [--flash FILE] [--gains FILE] [--sample-timeout-ms 1500]
//   kiwi-fw [--params FILE] [--rate-hz 1000] --write-gains FILE
//
// --plant sim: the drivetrain simulator runs in-process; the control tick is a
//   1 kHz timerfd (real time), the sensors and duties go through HostPowerStage.
//   A tick's cost is its CPU time, as a board's cycle counter measures it: a
//   busy desktop that deschedules the process delays ticks (counted as late
//   wake-ups in the summary) but does not make them overrun.
// --plant hil: sensors arrive as HilSensor* frames and duties leave as
//   HilActuator frames (docs/hil.md); each complete sample is one tick of a
//   simulated clock, so the drive runs in lock-step with kiwi-plant. Once the
//   plant has sent a sample, --sample-timeout-ms without one (plant gone,
//   cable pulled) makes the clock tick on in real time without samples, as a
//   board's hardware tick would: the firmware then raises hil_sensor_lost
//   after command_timeout_ms instead of waiting for ever (0: wait for ever).
//   Only time this process was awake to see samples counts: when the whole
//   machine stalls (user-mode-linux descheduled by its host), the plant
//   stalls too and nothing is missing.
// --params: the model parameter file the gains are designed from (CSV, see
//   model/params/); without it the paper's Ethon parameters.
// --gains: a gain file (kiwi::control::format_gain_file) designed for these
//   parameters and rate, instead of designing at start-up (a few seconds in a
//   debug build); --write-gains designs, writes that file and exits.
// --flash: the two parameter pages (created erased if missing); the node id
//   and every other drive parameter live there (set them over CAN, kiwi-ctl).
// Runs until SIGINT/SIGTERM and then prints a summary.
#include <poll.h>
#include <signal.h>
#include <time.h>

#include <CLI/CLI.hpp>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "command_line.hpp"
#include "drivetrain_plant.hpp"
#include "host/configuration.hpp"
#include "host_power_stage.hpp"
#include "kiwi/board/file_flash.hpp"
#include "kiwi/board/hil_board.hpp"
#include "kiwi/board/host_clock.hpp"
#include "kiwi/board/host_lines.hpp"
#include "kiwi/board/host_tick.hpp"
#include "kiwi/board/lockstep_timing.hpp"
#include "kiwi/board/socket_can.hpp"
#include "kiwi/board/watched_timeout.hpp"
#include "kiwi/control/design.hpp"
#include "kiwi/control/drive_controller.hpp"
#include "kiwi/control/gain_file.hpp"
#include "kiwi/control/per_wheel_pi.hpp"
#include "kiwi/firmware/drive_application.hpp"
#include "kiwi/model/builtin_parameters.hpp"
#include "kiwi/model/parameter_file.hpp"

namespace {

volatile sig_atomic_t g_stop = 0;

std::uint64_t monotonic_ns() {
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::uint64_t>(now.tv_sec) * 1'000'000'000U + static_cast<std::uint64_t>(now.tv_nsec);
}
void on_signal(int /*signal*/) {
  g_stop = 1;
}

struct Options {
  std::string interface_name;
  std::string plant;
  std::string params_path;
  std::string controller = "mimo";
  std::string flash_path;
  std::string gains_path;
  std::string write_gains_path;
  double rate_hz = 1000.0;
  long sample_timeout_ms = kiwi::board::lockstep::kDriveSampleTimeoutMs;  // of watched time
};

[[noreturn]] void usage(const std::string& problem) {
  if (!problem.empty()) {
    std::fprintf(stderr, "kiwi-fw: %s\n", problem.c_str());
  }
  std::fprintf(stderr,
               "usage: kiwi-fw --can IFACE --plant sim|hil [--params FILE] [--controller mimo|pi]\n"
               "               [--rate-hz HZ] [--flash FILE] [--gains FILE] [--sample-timeout-ms MS]\n"
               "       kiwi-fw [--params FILE] [--rate-hz HZ] --write-gains FILE\n");
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options options;
  CLI::App cli{"the drive application as a Linux process", "kiwi-fw"};
  cli.set_help_flag();  // usage() is the help
  bool help = false;
  cli.add_flag("-h,--help", help);
  cli.add_option("--can", options.interface_name);
  cli.add_option("--plant", options.plant);
  cli.add_option("--params", options.params_path);
  cli.add_option("--controller", options.controller);
  cli.add_option("--gains", options.gains_path);
  cli.add_option("--write-gains", options.write_gains_path);
  cli.add_option("--flash", options.flash_path);
  std::string sample_timeout_text;
  std::string rate_text;
  CLI::Option* sample_timeout = cli.add_option("--sample-timeout-ms", sample_timeout_text);
  CLI::Option* rate = cli.add_option("--rate-hz", rate_text);
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ExtrasError&) {
    const std::vector<std::string> extras = cli.remaining();
    usage("unknown option " + (extras.empty() ? std::string() : extras.front()));
  } catch (const CLI::ArgumentMismatch&) {
    usage(std::string("missing value for ") + argv[argc - 1]);
  } catch (const CLI::ParseError& error) {
    usage(error.what());
  }
  if (help) {
    usage("");
  }
  if (sample_timeout->count() > 0) {
    char* end = nullptr;
    options.sample_timeout_ms = std::strtol(sample_timeout_text.c_str(), &end, 10);
    if (end == sample_timeout_text.c_str() || *end != '\0' || options.sample_timeout_ms < 0 ||
        options.sample_timeout_ms > 60000) {
      usage("--sample-timeout-ms must be a whole number in 0..60000");
    }
  }
  if (rate->count() > 0) {
    char* end = nullptr;
    options.rate_hz = std::strtod(rate_text.c_str(), &end);
    if (end == rate_text.c_str() || *end != '\0' ||
        !(options.rate_hz >= 100.0 && options.rate_hz <= 20000.0)) {
      usage("--rate-hz must be a number in 100..20000");
    }
  }
  if (!options.write_gains_path.empty()) {
    return options;
  }
  if (options.interface_name.empty()) {
    usage("--can IFACE is required");
  }
  if (options.plant != "sim" && options.plant != "hil") {
    usage("--plant must be sim or hil");
  }
  if (options.controller != "mimo" && options.controller != "pi") {
    usage("--controller must be mimo or pi");
  }
  if (options.flash_path.empty()) {
    const char* directory = std::getenv("TMPDIR");
    options.flash_path = std::string(directory != nullptr ? directory : "/tmp") + "/kiwi-fw-" +
                         options.interface_name + ".flash";
  }
  return options;
}

template <typename Controller>
int run(const Options& options, const kiwi::model::Parameters& parameters, Controller& controller) {
  const bool hil = options.plant == "hil";
  const auto period_us = static_cast<std::uint32_t>(std::lround(1e6 / options.rate_hz));

  kiwi::board::SocketCan socket;
  if (!socket.open(options.interface_name.c_str())) {
    std::fprintf(stderr, "kiwi-fw: %s\n", socket.error());
    return 1;
  }
  kiwi::board::FileFlashPages flash;
  if (!flash.open(options.flash_path.c_str())) {
    std::fprintf(stderr, "kiwi-fw: parameter flash %s\n", flash.error());
    return 1;
  }
  kiwi::fw::HostPowerStage power_stage;
  kiwi::board::HostThreadCpuClock tick_cost_clock;
  kiwi::board::SimulatedTime simulated_time;
  kiwi::board::TimerfdTickSource timer_tick;
  kiwi::board::HostWatchdog watchdog;
  kiwi::board::HostDriverLines driver_lines;
  kiwi::board::FdConsole console{2};
  // --plant hil: the HIL board (boards/hil) over the socket, ticked by
  // simulated time once per sample. Simulated time stands still during a
  // tick, so a tick cannot overrun; its wall-clock cost is measured here
  // instead (tick_times_us).
  kiwi::board::HilBoard hil_board{socket, &simulated_time};
  const kiwi::hal::Board board =
      hil ? kiwi::hal::Board{hil_board, hil_board, hil_board, hil_board, simulated_time,
                             hil_board, watchdog,  flash,     hil_board, console}
          : kiwi::hal::Board{power_stage, power_stage, power_stage, socket,       tick_cost_clock,
                             timer_tick,  watchdog,    flash,       driver_lines, console};

  // SimulatedTime counts µs, HostThreadCpuClock ns (host/configuration.hpp).
  const kiwi::firmware::AppConfig config =
      hil ? kiwi::images::host::hil_configuration(parameters, period_us)
          : kiwi::images::host::simulated_plant_configuration(parameters, period_us);
  static std::array<kiwi::firmware::CaptureSample, kiwi::images::host::kCaptureSamples> capture_storage;
  kiwi::firmware::DriveApplication<Controller> app{board, controller, config, hil ? &hil_board : nullptr,
                                                   capture_storage};

  kiwi::hil::DrivetrainPlant plant{parameters, 1.0 / options.rate_hz, kiwi::hil::realistic_effects(1)};
  auto copy_plant_sensors = [&] {
    const kiwi::hil::SensorSample sample = plant.sample();
    kiwi::hal::AnalogSample analog;
    analog.motor_current_a = sample.motor_current_a;
    analog.bus_voltage_v = sample.bus_voltage_v;
    analog.current_sensing_available = sample.currents_valid;
    power_stage.set_sensors(sample.encoder_counts, analog);
  };
  copy_plant_sensors();
  app.start();  // loads parameters from flash, programs filters, starts the tick source
  std::printf("kiwi-fw: node %u on %s, plant %s, controller %s, %.0f Hz tick%s, parameters %s\n",
              app.node_id(), options.interface_name.c_str(), options.plant.c_str(),
              options.controller.c_str(), options.rate_hz,
              hil ? " (lock-step: one tick per sensor sample)" : "",
              app.parameters_from_defaults() ? "defaults" : options.flash_path.c_str());
  std::fflush(stdout);

  std::vector<std::uint32_t> tick_times_us;
  tick_times_us.reserve(hil ? 1'000'000 : 0);
  pollfd fds[2] = {{socket.fd(), POLLIN, 0}, {timer_tick.fd(), POLLIN, 0}};
  const nfds_t fd_count = hil ? 1 : 2;
  // Lock-step sensor loss: after the gap, ticks without a sample at the tick rate.
  const std::uint64_t sample_timeout_ns = static_cast<std::uint64_t>(options.sample_timeout_ms) * 1'000'000U;
  const std::uint64_t period_ns = static_cast<std::uint64_t>(period_us) * 1000U;
  constexpr std::uint64_t kMsNs = 1'000'000;
  kiwi::board::WatchedTimeout sample_watch{
      sample_timeout_ns, kiwi::board::lockstep::kLongestCountedGapMs * kMsNs, monotonic_ns()};
  bool free_running = false;
  std::uint64_t free_run_start_ns = 0;
  std::uint64_t free_run_ticks = 0;        // of the current gap
  std::uint64_t ticks_without_sample = 0;  // of the whole run
  while (g_stop == 0) {
    const int ready =
        ::poll(fds, fd_count, free_running ? 1 : static_cast<int>(kiwi::board::lockstep::kLongestSleepMs));
    if (ready < 0 && errno != EINTR) {
      std::fprintf(stderr, "kiwi-fw: poll: %s\n", std::strerror(errno));
      return 1;
    }
    app.run_background();  // the main loop's odometry, from the ticks of the last pass
    if (hil) {
      app.poll_can();
      while (hil_board.sample_pending()) {
        const std::uint64_t tick_start_ns = monotonic_ns();
        simulated_time.advance();  // one control period: the HIL board runs app.on_tick() and answers
        const std::uint64_t tick_ns = monotonic_ns() - tick_start_ns;
        if (tick_times_us.size() < tick_times_us.capacity()) {
          tick_times_us.push_back(static_cast<std::uint32_t>(tick_ns / 1000U));
        }
        app.poll_can();
        free_running = false;
        sample_watch.restart(monotonic_ns());
      }
      const std::uint64_t now_ns = monotonic_ns();
      if (sample_watch.expired(now_ns) && !free_running) {
        free_running = true;
        free_run_start_ns = now_ns;
        free_run_ticks = 0;
        std::printf("kiwi-fw: no sensor sample for %ld ms: ticking without samples\n",
                    options.sample_timeout_ms);
        std::fflush(stdout);
      }
      if (free_running) {
        const std::uint64_t due = (now_ns - free_run_start_ns) / period_ns;
        for (; free_run_ticks < due && !hil_board.sample_pending(); ++free_run_ticks) {
          simulated_time.advance();  // app.on_tick() without a sample: counts towards hil_sensor_lost
          ++ticks_without_sample;
          app.poll_can();
        }
      }
      continue;
    }
    if (fd_count > 1 && (fds[1].revents & POLLIN) != 0) {
      copy_plant_sensors();
      timer_tick.service(false);  // app.on_tick(): sensors -> controller -> PWM
      kiwi::hil::ActuatorCommand command;
      command.duty = power_stage.duties();
      command.mode = power_stage.mode();
      plant.step(command);
    }
    app.poll_can();
  }

  const auto& bad = app.bad_input();
  std::printf("kiwi-fw: %llu ticks, %u overruns, last tick %.1f us, state %u, faults 0x%04x\n",
              static_cast<unsigned long long>(app.tick().tick_count()), app.tick().report().overrun_count,
              static_cast<double>(app.tick().report().last_tick_time_us(config.cycles_per_us)),
              static_cast<unsigned>(app.state()), app.faults());
  std::printf(
      "kiwi-fw: bad input: wrong length %u, unknown id %u, out of range %u, other node %u, stale alive %u, "
      "wrong state %u, hil sequence %u, tx dropped %u\n",
      bad.wrong_length, bad.unknown_id, bad.out_of_range, bad.other_node, bad.stale_alive, bad.wrong_state,
      bad.hil_sequence_error, bad.tx_dropped);
  if (hil) {
    std::printf("kiwi-fw: lock-step ticks %llu, ticks without a sample %llu\n",
                static_cast<unsigned long long>(app.tick().tick_count() - ticks_without_sample),
                static_cast<unsigned long long>(ticks_without_sample));
    const auto tick_stats = kiwi::hil::summarize(tick_times_us);
    std::printf(
        "kiwi-fw: tick wall time (incl. preemption) median %u us, p99 %u us, max %u us over %zu ticks\n",
        tick_stats.median_us, tick_stats.p99_us, tick_stats.max_us, tick_stats.count);
  } else {
    std::printf("kiwi-fw: real-time ticks late %llu; true pose x %.3f m, y %.3f m, heading %.3f rad\n",
                static_cast<unsigned long long>(timer_tick.missed_ticks()), plant.pose().x_m,
                plant.pose().y_m, plant.pose().heading_rad);
  }
  return 0;
}

}  // namespace

namespace {
int run_main(int argc, char** argv) {
  const Options options = parse(argc, argv);
  struct sigaction action {};
  action.sa_handler = on_signal;
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);

  kiwi::model::Parameters parameters = kiwi::model::ethon_paper_parameters();
  kiwi::control::ControllerGains<float> gains;
  try {
    if (!options.params_path.empty()) {
      parameters = kiwi::model::load_parameters(options.params_path);
    }
    kiwi::control::ControllerGains<double> designed;
    if (!options.gains_path.empty()) {
      designed = kiwi::control::load_gain_file(options.gains_path);
      if (std::fabs(designed.mimo.ts_s * options.rate_hz - 1.0) > 1e-6) {
        std::fprintf(stderr, "kiwi-fw: %s: gains are for a %.6f s period, the tick is %.6f s\n",
                     options.gains_path.c_str(), designed.mimo.ts_s, 1.0 / options.rate_hz);
        return 2;
      }
    } else {
      designed = kiwi::control::design_controller_gains(parameters, 1.0 / options.rate_hz);
    }
    if (!options.write_gains_path.empty()) {
      std::FILE* file = std::fopen(options.write_gains_path.c_str(), "w");
      const std::string text = kiwi::control::format_gain_file(
          designed,
          "kiwi-fw --write-gains, parameters " +
              (options.params_path.empty() ? std::string("ethon-paper (built in)") : options.params_path));
      if (file == nullptr || std::fputs(text.c_str(), file) < 0 || std::fclose(file) != 0) {
        std::fprintf(stderr, "kiwi-fw: cannot write %s: %s\n", options.write_gains_path.c_str(),
                     std::strerror(errno));
        return 1;
      }
      std::printf("kiwi-fw: wrote gains for %.0f Hz to %s\n", options.rate_hz,
                  options.write_gains_path.c_str());
      return 0;
    }
    gains = kiwi::control::cast_gains<float>(designed);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "kiwi-fw: %s\n", error.what());
    return 2;
  }
  if (options.controller == "pi") {
    kiwi::control::PerWheelPiController<float> controller{gains};
    return run(options, parameters, controller);
  }
  kiwi::control::DriveController<float> controller{gains};
  return run(options, parameters, controller);
}
}  // namespace

// Anything the parsers or the libraries throw past run_main ends the program
// with its message, not with std::terminate.
int main(int argc, char** argv) {
  return kiwi::tools::run_reporting_errors("kiwi-fw", run_main, argc, argv, 2);
}
