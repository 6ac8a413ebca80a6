// kiwi-ctl: the commander for a kiwidrive on a SocketCAN bus.
//
//   kiwi-ctl --can IFACE [--node-id N] [--csv FILE] [--plot FILE.png] [--summary]
//            [--rate-hz 50] [--telemetry-period-ms 10] COMMAND [ARGS] [COMMAND [ARGS] ...]
//
// Commands run in order on one connection:
//   enable                      shutdown, switch on, enable operation (twist mode)
//   disable                     disable operation, then shutdown
//   fault-reset                 clear latched faults (drive goes to switch on disabled)
//   estop                       EmergencyStop frame
//   twist XI ETA OMEGA SECONDS  body twist (m/s, m/s, rad/s) streamed at --rate-hz
//                               for SECONDS of drive time (see Session::stream)
//   square SIDE SPEED OMEGA     a square of SIDE metres at SPEED m/s in the global
//                               frame while the body turns at OMEGA rad/s
//   silent SECONDS              send nothing for SECONDS of drive time (the command
//                               timeout must stop the drive)
// After enable, the current twist (zero at first) is re-sent every command
// period during every other command too, as a cyclic CAN master does.
//   monitor SECONDS             receive for SECONDS of drive time (with --live: print)
//   expect-state NAME           fail unless the last heartbeat says NAME
//   expect-fault NAME           fail unless fault NAME has been latched
//   expect-no-faults            fail if any fault bit was ever seen
//   expect-twist XI ETA OMEGA TOL    mean reported twist of the last 0.2 s within TOL
//   mark | expect-steady XI ETA OMEGA TOL   every sample since mark within TOL
//   expect-bad-input COUNT      the drive's bad-input counters sum to at least COUNT
//   param-read INDEX | param-write INDEX VALUE | param-save
// --csv records every EstimatedTwist sample with the commanded twist, odometry
// pose, motor currents, state and faults; --plot draws it (tools/kiwi-ctl/plot_run.py,
// /usr/bin/python3 + gnuplot; --truth FILE overlays kiwi-plant --csv's true path); --summary prints
// tracking error, peak current and the faults seen. Exit status 0 when every command and expectation held.
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "command_line.hpp"
#include "kiwi/board/host_clock.hpp"
#include "kiwi/board/socket_can.hpp"
#include "kiwi/model/constants.hpp"
#include "kiwi/protocol/frames.hpp"

#ifndef KIWI_CTL_PLOT_SCRIPT
#define KIWI_CTL_PLOT_SCRIPT "tools/kiwi-ctl/plot_run.py"
#endif

namespace {

using kiwi::protocol::DriveState;

// How long a drive may stay silent before a commander gives up on it, by
// default. The drive answers state commands and parameter requests at once
// and reports telemetry every few ms; this bounds only the wait for a drive
// that is gone. Lock-step HIL on a loaded machine may stall far longer.
constexpr double kDefaultSilentDriveS = 5.0;

const char* state_name(std::uint8_t state) {
  const std::string_view name = kiwi::protocol::name_of(static_cast<DriveState>(state));
  return name.empty() ? "unknown" : name.data();  // the generated names are string literals
}

std::string fault_names(std::uint16_t bits) {
  std::string names;
  for (std::size_t bit = 0; bit < kiwi::protocol::kFaultBitCount; ++bit) {
    if ((bits & (1U << bit)) != 0) {
      if (!names.empty()) {
        names += ',';  // piecewise: GCC 12 -O3 -Wrestrict false positive on "," + string
      }
      names += kiwi::protocol::kFaultNames[bit];
    }
  }
  return names.empty() ? "none" : names;
}

struct Twist {
  double xi_m_s = 0.0;
  double eta_m_s = 0.0;
  double omega_rad_s = 0.0;
};

struct Sample {
  double t_s;     // drive time (telemetry periods)
  double wall_s;  // commander's wall clock
  Twist commanded;
  Twist estimated;
  double x_m, y_m, heading_rad;
  double current_a[3];
  unsigned state;
  unsigned fault_bits;
};

class Session {
 public:
  Session(kiwi::board::SocketCan& bus, std::uint8_t node_id, double rate_hz)
      : bus_(bus), period_us_(static_cast<std::uint64_t>(1e6 / rate_hz)), node_id_(node_id) {
    const auto drive_frames = kiwi::protocol::host_acceptance_filters(node_id);
    bus_.set_filters(drive_frames.data(), drive_frames.size());
    start_us_ = clock_.now_us();
  }

  template <typename Message>
  void send(const Message& message) {
    kiwi::hal::CanFrame frame;
    kiwi::protocol::encode(message, node_id_, frame);
    int attempt = 0;
    for (; attempt < 50 && !bus_.send(frame); ++attempt) {
      ::usleep(1000);  // transmit queue full: wait for it, a commander may block
    }
    if (attempt == 50) {
      ++sends_dropped_;  // the bus stayed full for 50 ms: this frame is lost
    }
  }
  [[nodiscard]] std::uint64_t sends_dropped() const { return sends_dropped_; }

  void send_twist(const Twist& twist) {
    kiwi::protocol::TwistCommand command;
    command.xi_dot_m_s = static_cast<float>(twist.xi_m_s);
    command.eta_dot_m_s = static_cast<float>(twist.eta_m_s);
    command.omega_rad_s = static_cast<float>(twist.omega_rad_s);
    command.alive_counter = ++alive_;
    send(command);
    commanded_ = twist;
  }

  void send_state_command(kiwi::protocol::StateCommandCode code) {
    kiwi::protocol::StateCommand command;
    command.command = static_cast<std::uint8_t>(code);
    command.mode = static_cast<std::uint8_t>(kiwi::protocol::DriveMode::twist);
    send(command);
  }

  // Receives and decodes telemetry until the wall clock reaches deadline_us.
  // While streaming, the current command goes out every command period, as a
  // cyclic master does: the drive's command timeout runs from enable on.
  void pump_until(std::uint64_t deadline_us) {
    for (;;) {
      kiwi::hal::CanFrame frame;
      while (bus_.receive(frame)) {
        handle(frame);
      }
      std::uint64_t now = clock_.now_us();
      if (streaming_ && now >= next_command_us_) {
        send_twist(commanded_);
        next_command_us_ = now + period_us_;
      }
      now = clock_.now_us();
      if (now >= deadline_us) {
        return;
      }
      const std::uint64_t until =
          streaming_ && next_command_us_ < deadline_us ? next_command_us_ : deadline_us;
      bus_.wait_readable(static_cast<std::int64_t>(until > now ? until - now : 0));
    }
  }
  void set_streaming(bool streaming) {
    streaming_ = streaming;
    next_command_us_ = clock_.now_us();
  }
  void pump_for(double seconds) { pump_until(clock_.now_us() + static_cast<std::uint64_t>(seconds * 1e6)); }

  // Waits for the next heartbeat (one received from now on); false when the
  // drive stays silent for `seconds` of wall time.
  bool wait_for_fresh_heartbeat(double seconds) {
    const std::uint64_t seen = heartbeats_received_;
    const std::uint64_t deadline = clock_.now_us() + static_cast<std::uint64_t>(seconds * 1e6);
    while (heartbeats_received_ == seen && clock_.now_us() < deadline) {
      pump_for(0.01);
    }
    return heartbeats_received_ != seen;
  }
  // The same for the next complete round of diagnostics frames.
  bool wait_for_fresh_diagnostics(double seconds) {
    const std::uint64_t seen = diagnostics_received_;
    const std::uint64_t deadline = clock_.now_us() + static_cast<std::uint64_t>(seconds * 1e6);
    while (diagnostics_received_ == seen && clock_.now_us() < deadline) {
      pump_for(0.01);
    }
    return diagnostics_received_ != seen;
  }

  // The drive reports a state change at once, so this returns as soon as the
  // drive has acted; `seconds` only bounds the wait for a silent drive.
  bool wait_for_state(DriveState wanted, double seconds) {
    const std::uint64_t deadline = clock_.now_us() + static_cast<std::uint64_t>(seconds * 1e6);
    while (clock_.now_us() < deadline) {
      pump_for(0.02);
      if (have_heartbeat_ && heartbeat_.state == static_cast<std::uint8_t>(wanted)) {
        return true;
      }
    }
    return false;
  }

  // Streams twist(t) at the command rate for `seconds` of drive time, t being
  // drive time since the stream's start. Drive time comes from the telemetry
  // (one EstimatedTwist per telemetry period of the drive's clock): in
  // lock-step HIL the drive's simulated time may run slower or faster than
  // the wall clock, and a scripted motion must follow the drive's time to be
  // the motion asked for. Gives up only when the drive stops reporting.
  template <typename TwistOfTime>
  bool stream(double seconds, TwistOfTime twist_of_time) {
    const bool was_streaming = streaming_;
    streaming_ = false;  // this loop sends
    const std::size_t first_sample = samples_.size();
    ReportWatch watch = watch_reports();
    std::uint64_t next = clock_.now_us();
    bool complete = true;
    for (;;) {
      const double t = static_cast<double>(samples_.size() - first_sample) * telemetry_period_s_;
      if (t >= seconds) {
        break;
      }
      if (!still_reporting(watch)) {
        complete = false;
        break;
      }
      send_twist(twist_of_time(t));
      // A stalled commander resumes at the command period, not with a burst.
      next = std::max(next + period_us_, clock_.now_us());
      pump_until(next);
    }
    streaming_ = was_streaming;
    next_command_us_ = next;
    return complete;
  }

  // Receives (and, while streaming, sends) for `seconds` of drive time; gives
  // up, as stream() does, only when the drive stops reporting.
  bool pump_drive_time(double seconds) {
    const std::size_t first_sample = samples_.size();
    ReportWatch watch = watch_reports();
    while (static_cast<double>(samples_.size() - first_sample) * telemetry_period_s_ < seconds) {
      if (!still_reporting(watch)) {
        return false;
      }
      pump_for(0.01);
    }
    return true;
  }
  [[nodiscard]] double heading_rad() const { return pose_.heading_rad; }
  [[nodiscard]] double now_s() const { return static_cast<double>(clock_.now_us() - start_us_) * 1e-6; }
  [[nodiscard]] bool have_heartbeat() const { return have_heartbeat_; }
  [[nodiscard]] const kiwi::protocol::Heartbeat& heartbeat() const { return heartbeat_; }
  [[nodiscard]] std::uint16_t faults_seen() const { return faults_seen_; }
  [[nodiscard]] const std::vector<Sample>& samples() const { return samples_; }
  [[nodiscard]] double peak_current_a() const { return peak_current_a_; }
  [[nodiscard]] const kiwi::protocol::DiagnosticsInput& diagnostics_input() const {
    return diagnostics_input_;
  }
  [[nodiscard]] const kiwi::protocol::DiagnosticsProtocol& diagnostics_protocol() const {
    return diagnostics_protocol_;
  }
  [[nodiscard]] bool have_diagnostics() const { return have_diagnostics_; }
  [[nodiscard]] const kiwi::protocol::EstimatedTwist& estimated() const { return estimated_; }
  [[nodiscard]] bool parameter_answered(kiwi::protocol::ParameterResponse& response) {
    if (!have_parameter_response_) {
      return false;
    }
    response = parameter_response_;
    have_parameter_response_ = false;
    return true;
  }
  void set_live(bool live) { live_ = live; }
  void set_telemetry_period_s(double period_s) { telemetry_period_s_ = period_s; }
  void set_silent_drive_s(double seconds) { silent_drive_s_ = seconds; }

 private:
  // A timed motion ends early only on a drive gone silent: under lock-step on
  // a loaded machine the drive's time may run at a few percent of the wall
  // clock's, so no bound on the total wall time is right for every machine.
  struct ReportWatch {
    std::size_t samples_seen;
    std::uint64_t last_report_us;
  };
  ReportWatch watch_reports() const { return {samples_.size(), clock_.now_us()}; }
  bool still_reporting(ReportWatch& watch) const {
    const std::uint64_t now = clock_.now_us();
    if (samples_.size() != watch.samples_seen) {
      watch = {samples_.size(), now};
      return true;
    }
    return now - watch.last_report_us < static_cast<std::uint64_t>(silent_drive_s_ * 1e6);
  }

  void handle(const kiwi::hal::CanFrame& frame) {
    const std::uint16_t base = frame.id & kiwi::protocol::kBaseIdMask;
    using namespace kiwi::protocol;
    if (base == Heartbeat::kBaseId && decode(frame, heartbeat_) == DecodeStatus::ok) {
      have_heartbeat_ = true;
      ++heartbeats_received_;
      faults_seen_ = static_cast<std::uint16_t>(faults_seen_ | heartbeat_.fault_bits);
      if (live_) {
        std::printf(
            "t %7.2f s  %-22s faults %-18s twist %+6.3f %+6.3f %+6.3f  pose %+7.3f %+7.3f %+6.3f  I %5.2f "
            "%5.2f %5.2f A\n",
            now_s(), state_name(heartbeat_.state), fault_names(heartbeat_.fault_bits).c_str(),
            static_cast<double>(estimated_.xi_dot_m_s), static_cast<double>(estimated_.eta_dot_m_s),
            static_cast<double>(estimated_.omega_rad_s), static_cast<double>(pose_.x_m),
            static_cast<double>(pose_.y_m), static_cast<double>(pose_.heading_rad),
            static_cast<double>(currents_.motor_current_1_a),
            static_cast<double>(currents_.motor_current_2_a),
            static_cast<double>(currents_.motor_current_3_a));
        std::fflush(stdout);
      }
    } else if (base == EstimatedTwist::kBaseId && decode(frame, estimated_) == DecodeStatus::ok) {
      Sample sample{};
      // Drive time: EstimatedTwist comes once per telemetry period of the
      // drive's own clock, which in lock-step HIL is simulated time and may
      // run slower or faster than the wall clock.
      sample.t_s = static_cast<double>(samples_.size()) * telemetry_period_s_;
      sample.wall_s = now_s();
      sample.commanded = commanded_;
      sample.estimated = {estimated_.xi_dot_m_s, estimated_.eta_dot_m_s, estimated_.omega_rad_s};
      sample.x_m = pose_.x_m;
      sample.y_m = pose_.y_m;
      sample.heading_rad = pose_.heading_rad;
      sample.current_a[0] = currents_.motor_current_1_a;
      sample.current_a[1] = currents_.motor_current_2_a;
      sample.current_a[2] = currents_.motor_current_3_a;
      sample.state = heartbeat_.state;
      sample.fault_bits = heartbeat_.fault_bits;
      samples_.push_back(sample);
    } else if (base == OdometryPose::kBaseId) {
      decode(frame, pose_);
    } else if (base == MotorCurrents::kBaseId && decode(frame, currents_) == DecodeStatus::ok) {
      for (float current :
           {currents_.motor_current_1_a, currents_.motor_current_2_a, currents_.motor_current_3_a}) {
        peak_current_a_ = std::fmax(peak_current_a_, std::fabs(static_cast<double>(current)));
      }
    } else if (base == DiagnosticsInput::kBaseId && decode(frame, diagnostics_input_) == DecodeStatus::ok) {
      have_diagnostics_ = true;
    } else if (base == DiagnosticsProtocol::kBaseId &&
               decode(frame, diagnostics_protocol_) == DecodeStatus::ok && have_diagnostics_) {
      ++diagnostics_received_;  // the input counters came just before, in the same round
    } else if (base == ParameterResponse::kBaseId && decode(frame, parameter_response_) == DecodeStatus::ok) {
      have_parameter_response_ = true;
    }
  }

  // Widest members first: no padding between them.
  kiwi::board::SocketCan& bus_;
  kiwi::board::HostClock clock_;
  std::uint64_t period_us_;
  std::uint64_t start_us_ = 0;
  std::uint64_t next_command_us_ = 0;
  std::uint64_t sends_dropped_ = 0;
  std::uint64_t heartbeats_received_ = 0;
  std::uint64_t diagnostics_received_ = 0;
  double telemetry_period_s_ = 0.01;
  double silent_drive_s_ = kDefaultSilentDriveS;
  double peak_current_a_ = 0.0;
  std::vector<Sample> samples_;
  Twist commanded_;
  kiwi::protocol::Heartbeat heartbeat_;
  kiwi::protocol::EstimatedTwist estimated_;
  kiwi::protocol::OdometryPose pose_;
  kiwi::protocol::MotorCurrents currents_;
  kiwi::protocol::DiagnosticsInput diagnostics_input_;
  kiwi::protocol::DiagnosticsProtocol diagnostics_protocol_;
  kiwi::protocol::ParameterResponse parameter_response_;
  std::uint16_t faults_seen_ = 0;
  std::uint8_t node_id_;
  std::uint8_t alive_ = 0;
  bool streaming_ = false;
  bool have_heartbeat_ = false;
  bool live_ = false;
  bool have_diagnostics_ = false;
  bool have_parameter_response_ = false;
};

// A square of `side` metres traversed at `speed` in the global frame while the
// body turns at `omega`: the body-frame twist is the global velocity rotated
// by minus the robot's heading as its odometry reports it (closing the loop
// on heading, which lags the commanded turn while omega ramps up).
Twist square_twist(double t_s, double side_m, double speed_m_s, double omega_rad_s, double heading) {
  const double leg_s = side_m / speed_m_s;
  const int leg = static_cast<int>(t_s / leg_s) % 4;
  const double direction = leg * kiwi::model::kPi / 2.0;
  const double vx = speed_m_s * std::cos(direction);
  const double vy = speed_m_s * std::sin(direction);
  Twist twist;
  twist.xi_m_s = std::cos(heading) * vx + std::sin(heading) * vy;
  twist.eta_m_s = -std::sin(heading) * vx + std::cos(heading) * vy;
  twist.omega_rad_s = omega_rad_s;
  return twist;
}

bool write_csv(const std::string& path, const std::vector<Sample>& samples) {
  std::FILE* file = std::fopen(path.c_str(), "w");
  if (file == nullptr) {
    std::fprintf(stderr, "kiwi-ctl: %s: %s\n", path.c_str(), std::strerror(errno));
    return false;
  }
  std::fprintf(file,
               "t_s,wall_s,cmd_xi_m_s,cmd_eta_m_s,cmd_omega_rad_s,est_xi_m_s,est_eta_m_s,est_omega_rad_s,"
               "pose_x_m,pose_y_m,"
               "pose_heading_rad,current_1_a,current_2_a,current_3_a,state,fault_bits\n");
  for (const Sample& s : samples) {
    std::fprintf(file, "%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.3f,%.3f,%.3f,%u,%u\n", s.t_s,
                 s.wall_s, s.commanded.xi_m_s, s.commanded.eta_m_s, s.commanded.omega_rad_s,
                 s.estimated.xi_m_s, s.estimated.eta_m_s, s.estimated.omega_rad_s, s.x_m, s.y_m,
                 s.heading_rad, s.current_a[0], s.current_a[1], s.current_a[2], s.state, s.fault_bits);
  }
  return std::fclose(file) == 0;
}

void print_summary(const Session& session) {
  const auto& samples = session.samples();
  double linear_sq = 0.0;
  double angular_sq = 0.0;
  double path_sq = 0.0;
  double path_max = 0.0;
  std::size_t moving = 0;
  // Commanded path: the commanded body twist integrated in the global frame
  // at the robot's reported heading (where the commands would have taken it
  // had the twist been tracked exactly), from the first sample's position.
  double cx = samples.empty() ? 0.0 : samples.front().x_m;
  double cy = samples.empty() ? 0.0 : samples.front().y_m;
  for (std::size_t k = 1; k < samples.size(); ++k) {
    const Sample& previous = samples[k - 1];
    const Sample& s = samples[k];
    const double dt = s.t_s - previous.t_s;
    const double ch = previous.heading_rad;
    cx += (std::cos(ch) * previous.commanded.xi_m_s - std::sin(ch) * previous.commanded.eta_m_s) * dt;
    cy += (std::sin(ch) * previous.commanded.xi_m_s + std::cos(ch) * previous.commanded.eta_m_s) * dt;
    const double path_error = std::hypot(s.x_m - cx, s.y_m - cy);
    path_sq += path_error * path_error;
    path_max = std::fmax(path_max, path_error);
    const double dxi = s.estimated.xi_m_s - s.commanded.xi_m_s;
    const double deta = s.estimated.eta_m_s - s.commanded.eta_m_s;
    linear_sq += dxi * dxi + deta * deta;
    const double domega = s.estimated.omega_rad_s - s.commanded.omega_rad_s;
    angular_sq += domega * domega;
    ++moving;
  }
  const double n = moving > 0 ? static_cast<double>(moving) : 1.0;
  std::printf("==== kiwi-ctl summary ====\n");
  std::printf("samples            %zu EstimatedTwist frames over %.1f s\n", samples.size(),
              samples.empty() ? 0.0 : samples.back().t_s - samples.front().t_s);
  std::printf("twist tracking     RMS linear %.4f m/s, RMS angular %.4f rad/s (commanded vs estimated)\n",
              std::sqrt(linear_sq / n), std::sqrt(angular_sq / n));
  std::printf("path tracking      RMS %.4f m, max %.4f m (odometry vs integrated command)\n",
              std::sqrt(path_sq / n), path_max);
  if (!samples.empty()) {
    std::printf("final pose         x %+.3f m, y %+.3f m, heading %+.3f rad (commanded x %+.3f, y %+.3f)\n",
                samples.back().x_m, samples.back().y_m, samples.back().heading_rad, cx, cy);
  }
  std::printf("peak motor current %.2f A\n", session.peak_current_a());
  std::printf("frames not sent    %llu (transmit queue full for 50 ms)\n",
              static_cast<unsigned long long>(session.sends_dropped()));
  std::printf("faults seen        %s\n", fault_names(session.faults_seen()).c_str());
  if (session.have_heartbeat()) {
    std::printf("final state        %s, bad input frames %u\n", state_name(session.heartbeat().state),
                session.heartbeat().bad_input_total);
  }
  if (session.have_diagnostics()) {
    const auto& in = session.diagnostics_input();
    const auto& pr = session.diagnostics_protocol();
    std::printf(
        "bad input detail   wrong length %u, unknown id %u, out of range %u, other node %u, stale alive %u, "
        "wrong state %u, hil sequence %u, tx dropped %u\n",
        in.wrong_length_count, in.unknown_id_count, in.out_of_range_count, in.other_node_count,
        pr.stale_alive_count, pr.wrong_state_count, pr.hil_sequence_error_count, pr.tx_dropped_count);
  }
}

int fault_bit_of(const std::string& name) {
  for (std::size_t bit = 0; bit < kiwi::protocol::kFaultBitCount; ++bit) {
    if (name == kiwi::protocol::kFaultNames[bit]) {
      return static_cast<int>(bit);
    }
  }
  return -1;
}

int state_of(const std::string& name) {
  DriveState state{};
  return kiwi::protocol::parse(name, state) ? static_cast<int>(state) : -1;
}

constexpr const char* kUsage =
    "usage: kiwi-ctl --can IFACE [--node-id N] [--csv FILE] [--plot FILE.png] [--truth FILE] "
    "[--summary] [--live]\n"
    "                [--rate-hz HZ] COMMAND [ARGS] ...\n";
constexpr const char* kCommands =
    "commands: enable | disable | fault-reset | estop | twist XI ETA OMEGA SECONDS |\n"
    "          square SIDE SPEED OMEGA | silent SECONDS | monitor SECONDS | expect-state NAME |\n"
    "          expect-fault NAME | expect-no-faults | expect-twist XI ETA OMEGA TOL | mark |\n"
    "          expect-steady XI ETA OMEGA TOL | expect-bad-input COUNT |\n"
    "          param-read I | param-write I VALUE | param-save\n";

[[noreturn]] void usage(const std::string& problem) {
  if (!problem.empty()) {
    std::fprintf(stderr, "kiwi-ctl: %s\n", problem.c_str());
  }
  std::fprintf(stderr, "%s%s", kUsage, kCommands);
  std::exit(2);
}

double number_arg(const std::vector<std::string>& args, std::size_t& i, const char* what) {
  if (i >= args.size()) {
    usage(std::string("missing ") + what);
  }
  char* end = nullptr;
  const double value = std::strtod(args[i].c_str(), &end);
  if (end == args[i].c_str() || *end != '\0' || !std::isfinite(value)) {
    usage(std::string(what) + " must be a number, not '" + args[i] + "'");
  }
  ++i;
  return value;
}

}  // namespace

namespace {
int run_main(int argc, char** argv) {
  // Line by line even into a file or a pipe: scripts wait for its lines while it runs.
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  std::string interface_name;
  std::string csv_path;
  std::string plot_path;
  std::string truth_path;
  bool summary = false;
  bool live = false;
  unsigned node_id = kiwi::protocol::kDefaultNodeId;
  double rate_hz = 50.0;
  double telemetry_period_ms = 10.0;  // the drive's twist_period_ms parameter (default)
  double silent_drive_s = kDefaultSilentDriveS;
  // Options first, then the command sequence: the first argument that is not
  // an option starts it, and the rest (negative numbers included) belong to it.
  CLI::App app{"kiwi-ctl: the commander for a kiwidrive on a SocketCAN bus", "kiwi-ctl"};
  app.footer(kCommands);
  app.prefix_command();
  app.add_option("--can", interface_name, "SocketCAN interface")->option_text("IFACE");
  app.add_option("--node-id", node_id, "the drive's node id (0..15)")->option_text("N");
  app.add_option("--csv", csv_path, "record every EstimatedTwist sample")->option_text("FILE");
  app.add_option("--plot", plot_path, "draw the --csv recording")->option_text("FILE.png");
  app.add_option("--truth", truth_path, "overlay kiwi-plant --csv's true path on the plot")
      ->option_text("FILE");
  app.add_flag("--summary", summary, "print tracking error, peak current and faults seen");
  app.add_flag("--live", live, "print telemetry at the heartbeat rate");
  app.add_option("--rate-hz", rate_hz, "command rate (1..1000)")->option_text("HZ");
  app.add_option("--telemetry-period-ms", telemetry_period_ms, "the drive's twist_period_ms")
      ->option_text("MS");
  app.add_option("--silent-drive-s", silent_drive_s,
                 "give up on a drive silent this long (wall time; default 5)")
      ->option_text("S")
      ->envname("KIWI_CTL_SILENT_DRIVE_S");
  kiwi::tools::parse_or_exit(app, argc, argv, usage);
  if (node_id > kiwi::protocol::kNodeIdMax) {
    usage("--node-id must be 0..15");
  }
  if (!(rate_hz >= 1.0 && rate_hz <= 1000.0)) {
    usage("--rate-hz must be 1..1000");
  }
  if (!(telemetry_period_ms > 0.0)) {
    usage("--telemetry-period-ms must be positive");
  }
  if (!(silent_drive_s > 0.0)) {
    usage("--silent-drive-s must be positive");
  }
  const std::vector<std::string> commands = app.remaining();
  if (interface_name.empty() || commands.empty()) {
    usage(interface_name.empty() ? "--can IFACE is required" : "no command");
  }

  kiwi::board::SocketCan bus;
  if (!bus.open(interface_name.c_str())) {
    std::fprintf(stderr, "kiwi-ctl: %s\n", bus.error());
    return 1;
  }
  Session session{bus, static_cast<std::uint8_t>(node_id), rate_hz};
  session.set_live(live);
  session.set_telemetry_period_s(telemetry_period_ms * 1e-3);
  session.set_silent_drive_s(silent_drive_s);
  using kiwi::protocol::StateCommandCode;
  bool ok = true;
  std::size_t mark = 0;
  for (std::size_t i = 0; i < commands.size() && ok;) {
    const std::string& command = commands[i++];
    if (command == "enable") {
      if (!session.wait_for_fresh_heartbeat(silent_drive_s)) {
        std::fprintf(stderr,
                     "kiwi-ctl: no Heartbeat from node %u on %s within %.0f s: is the drive powered and on "
                     "this bus, is its node id %u, is %s up?\n",
                     node_id, interface_name.c_str(), silent_drive_s, node_id, interface_name.c_str());
        ok = false;
        break;
      }
      const std::pair<StateCommandCode, DriveState> steps[] = {
          {StateCommandCode::shutdown, DriveState::ready_to_switch_on},
          {StateCommandCode::switch_on, DriveState::switched_on},
          {StateCommandCode::enable_operation, DriveState::operation_enabled}};
      for (const auto& [code, wanted] : steps) {
        session.send_state_command(code);
        if (code == StateCommandCode::enable_operation) {
          session.send_twist({});
          session.set_streaming(true);  // zero twist until told otherwise
        }
        if (!session.wait_for_state(wanted, silent_drive_s)) {
          std::fprintf(stderr, "kiwi-ctl: enable: drive stayed in %s (faults %s), wanted %s\n",
                       state_name(session.heartbeat().state),
                       fault_names(session.heartbeat().fault_bits).c_str(),
                       state_name(static_cast<std::uint8_t>(wanted)));
          ok = false;
          break;
        }
      }
      if (ok) {
        std::printf("kiwi-ctl: operation enabled\n");
      }
    } else if (command == "disable") {
      session.set_streaming(false);
      session.send_twist({});
      session.send_state_command(StateCommandCode::disable_operation);
      session.wait_for_state(DriveState::switched_on, silent_drive_s);
      session.send_state_command(StateCommandCode::shutdown);
      ok = session.wait_for_state(DriveState::ready_to_switch_on, silent_drive_s);
      std::printf("kiwi-ctl: disabled: %s\n", state_name(session.heartbeat().state));
    } else if (command == "fault-reset") {
      session.send_state_command(StateCommandCode::fault_reset);
      ok = session.wait_for_state(DriveState::switch_on_disabled, silent_drive_s);
    } else if (command == "estop") {
      kiwi::protocol::EmergencyStop stop;
      stop.source = 1;
      session.send(stop);
      session.pump_for(0.2);
    } else if (command == "twist") {
      Twist twist;
      twist.xi_m_s = number_arg(commands, i, "XI");
      twist.eta_m_s = number_arg(commands, i, "ETA");
      twist.omega_rad_s = number_arg(commands, i, "OMEGA");
      const double seconds = number_arg(commands, i, "SECONDS");
      std::printf("kiwi-ctl: twist %.3f m/s, %.3f m/s, %.3f rad/s for %.1f s\n", twist.xi_m_s, twist.eta_m_s,
                  twist.omega_rad_s, seconds);
      ok = session.stream(seconds, [&](double) { return twist; });
    } else if (command == "square") {
      const double side = number_arg(commands, i, "SIDE");
      const double speed = number_arg(commands, i, "SPEED");
      const double omega = number_arg(commands, i, "OMEGA");
      if (side <= 0.0 || speed <= 0.0) {
        usage("square wants a positive SIDE and SPEED");
      }
      const double seconds = 4.0 * side / speed;
      std::printf("kiwi-ctl: square of %.2f m at %.2f m/s while turning at %.2f rad/s (%.1f s)\n", side,
                  speed, omega, seconds);
      ok = session.stream(seconds, [&](double t) {
        return square_twist(t, side, speed, omega, session.heading_rad());
      }) && session.stream(1.0, [](double) { return Twist{}; });  // come to rest on command
    } else if (command == "silent" || command == "monitor") {
      const double seconds = number_arg(commands, i, "SECONDS");
      if (command == "silent") {
        session.set_streaming(false);  // the commander "dies"
      }
      ok = session.pump_drive_time(seconds);
    } else if (command == "expect-state") {
      if (i >= commands.size()) {
        usage("expect-state needs a state name");
      }
      const std::string& name = commands[i++];
      if (state_of(name) < 0) {
        usage("unknown state " + name);
      }
      ok = session.wait_for_fresh_heartbeat(silent_drive_s) && session.heartbeat().state == state_of(name);
      std::printf("kiwi-ctl: expect state %s: %s (is %s)\n", name.c_str(), ok ? "yes" : "NO",
                  state_name(session.heartbeat().state));
    } else if (command == "expect-fault") {
      if (i >= commands.size()) {
        usage("expect-fault needs a fault name");
      }
      const std::string& name = commands[i++];
      const int bit = fault_bit_of(name);
      if (bit < 0) {
        usage("unknown fault " + name);
      }
      ok = session.wait_for_fresh_heartbeat(silent_drive_s) &&
           (session.heartbeat().fault_bits & (1U << bit)) != 0;
      std::printf("kiwi-ctl: expect fault %s latched: %s (faults %s)\n", name.c_str(), ok ? "yes" : "NO",
                  fault_names(session.heartbeat().fault_bits).c_str());
    } else if (command == "expect-twist") {
      // Mean of the last 0.2 s (drive time) of EstimatedTwist samples.
      const Twist wanted{number_arg(commands, i, "XI"), number_arg(commands, i, "ETA"),
                         number_arg(commands, i, "OMEGA")};
      const double tolerance = number_arg(commands, i, "TOLERANCE");
      const auto& samples = session.samples();
      const std::size_t count = std::min<std::size_t>(samples.size(), 20);
      Twist mean;
      for (std::size_t k = samples.size() - count; k < samples.size(); ++k) {
        mean.xi_m_s += samples[k].estimated.xi_m_s / static_cast<double>(count);
        mean.eta_m_s += samples[k].estimated.eta_m_s / static_cast<double>(count);
        mean.omega_rad_s += samples[k].estimated.omega_rad_s / static_cast<double>(count);
      }
      ok = count > 0 && std::fabs(mean.xi_m_s - wanted.xi_m_s) <= tolerance &&
           std::fabs(mean.eta_m_s - wanted.eta_m_s) <= tolerance &&
           std::fabs(mean.omega_rad_s - wanted.omega_rad_s) <= tolerance;
      std::printf(
          "kiwi-ctl: expect twist %+.3f %+.3f %+.3f (±%.3f): reported %+.3f %+.3f %+.3f over %zu samples: "
          "%s\n",
          wanted.xi_m_s, wanted.eta_m_s, wanted.omega_rad_s, tolerance, mean.xi_m_s, mean.eta_m_s,
          mean.omega_rad_s, count, ok ? "yes" : "NO");
    } else if (command == "mark") {
      mark = session.samples().size();
    } else if (command == "expect-steady") {
      // Every sample since the last mark within TOLERANCE of the twist.
      const Twist wanted{number_arg(commands, i, "XI"), number_arg(commands, i, "ETA"),
                         number_arg(commands, i, "OMEGA")};
      const double tolerance = number_arg(commands, i, "TOLERANCE");
      const auto& samples = session.samples();
      double worst = 0.0;
      for (std::size_t k = mark; k < samples.size(); ++k) {
        const Twist& e = samples[k].estimated;
        worst = std::fmax(worst, std::fmax(std::fabs(e.xi_m_s - wanted.xi_m_s),
                                           std::fmax(std::fabs(e.eta_m_s - wanted.eta_m_s),
                                                     std::fabs(e.omega_rad_s - wanted.omega_rad_s))));
      }
      const std::size_t count = samples.size() > mark ? samples.size() - mark : 0;
      ok = count > 0 && worst <= tolerance;
      std::printf(
          "kiwi-ctl: expect steady twist %+.3f %+.3f %+.3f (±%.3f): worst deviation %.4f over %zu samples: "
          "%s\n",
          wanted.xi_m_s, wanted.eta_m_s, wanted.omega_rad_s, tolerance, worst, count, ok ? "yes" : "NO");
    } else if (command == "expect-bad-input") {
      const double at_least = number_arg(commands, i, "COUNT");
      // Diagnostics come once a second of drive time, which in lock-step HIL may run slower than the wall
      // clock.
      session.wait_for_fresh_diagnostics(10.0 + silent_drive_s);
      const auto& in = session.diagnostics_input();
      const auto& pr = session.diagnostics_protocol();
      const double counted = static_cast<double>(in.wrong_length_count) + in.unknown_id_count +
                             in.out_of_range_count + in.other_node_count + pr.stale_alive_count +
                             pr.wrong_state_count;
      ok = session.have_diagnostics() && counted >= at_least;
      std::printf(
          "kiwi-ctl: expect at least %.0f bad frames counted: %.0f (wrong length %u, unknown id %u, out of "
          "range %u, other node %u, stale alive %u, wrong state %u): %s\n",
          at_least, counted, in.wrong_length_count, in.unknown_id_count, in.out_of_range_count,
          in.other_node_count, pr.stale_alive_count, pr.wrong_state_count, ok ? "yes" : "NO");
    } else if (command == "expect-no-faults") {
      ok = session.faults_seen() == 0;
      std::printf("kiwi-ctl: expect no faults: %s (seen %s)\n", ok ? "yes" : "NO",
                  fault_names(session.faults_seen()).c_str());
    } else if (command == "param-read" || command == "param-write" || command == "param-save") {
      kiwi::protocol::ParameterRequest request;
      if (command == "param-save") {
        request.operation = static_cast<std::uint8_t>(kiwi::protocol::ParameterOperation::save);
      } else {
        request.index = static_cast<std::uint8_t>(number_arg(commands, i, "INDEX"));
        request.operation =
            static_cast<std::uint8_t>(command == "param-read" ? kiwi::protocol::ParameterOperation::read
                                                              : kiwi::protocol::ParameterOperation::write);
        if (command == "param-write") {
          request.value_milli =
              static_cast<std::int32_t>(std::lround(number_arg(commands, i, "VALUE") * 1000.0));
        }
      }
      session.send(request);
      kiwi::protocol::ParameterResponse response;
      bool answered = false;
      const std::uint64_t give_up_us = static_cast<std::uint64_t>(silent_drive_s * 1e6);
      for (std::uint64_t waited_us = 0; waited_us < give_up_us && !answered; waited_us += 20'000) {
        session.pump_for(0.02);
        answered = session.parameter_answered(response);
      }
      ok = answered && response.status == 0;
      std::printf("kiwi-ctl: %s index %u: %s, status %u, value %.3f\n", command.c_str(), response.index,
                  answered ? "answered" : "NO ANSWER", response.status, response.value_milli * 1e-3);
    } else {
      usage("unknown command " + command);
    }
  }

  if (!csv_path.empty() && !write_csv(csv_path, session.samples())) {
    ok = false;
  }
  if (summary) {
    print_summary(session);
  }
  if (!plot_path.empty()) {
    if (csv_path.empty()) {
      std::fprintf(stderr, "kiwi-ctl: --plot needs --csv\n");
      return 2;
    }
    const std::string plot_command = std::string("/usr/bin/python3 '") + KIWI_CTL_PLOT_SCRIPT + "' '" +
                                     csv_path + "' '" + plot_path + "'" +
                                     (truth_path.empty() ? std::string() : " '" + truth_path + "'");
    if (std::system(plot_command.c_str()) != 0) {
      std::fprintf(stderr, "kiwi-ctl: plotting failed: %s\n", plot_command.c_str());
      ok = false;
    }
  }
  return ok ? 0 : 1;
}
}  // namespace

// Anything the parsers or the libraries throw past run_main ends the program
// with its message, not with std::terminate.
int main(int argc, char** argv) {
  return kiwi::tools::run_reporting_errors("kiwi-ctl", run_main, argc, argv, 2);
}
