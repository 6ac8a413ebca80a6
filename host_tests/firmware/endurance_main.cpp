// A simulated hour of driving: the firmware
// application with DriveController<float> on the simulated drivetrain
// (friction, current noise, rotating body frame), in-process at 1 kHz, a
// repeating pattern of twists and stops. Prints the figures and fails
// (exit 1) when the estimates drift or the memory grows:
//   - odometry pose against the plant's true pose, wheel-speed estimate
//     against the plant's wheel speeds: after 1 s, after the first 12 s
//     loop of the pattern and after the last one (same phase: comparable);
//   - resident set size (VmRSS) and its peak (VmHWM) after the first
//     simulated second and at the end.
//   firmware_endurance [--seconds 3600]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "simulated_robot.hpp"

// GCC names AddressSanitizer with a macro, clang with a feature test.
#if defined(__SANITIZE_ADDRESS__)
#define KIWI_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define KIWI_UNDER_ASAN 1
#endif
#endif
#ifndef KIWI_UNDER_ASAN
#define KIWI_UNDER_ASAN 0
#endif

namespace {

using Robot = kiwi::test::SimulatedRobot<kiwi::test::MimoController>;

long status_kb(const char* field) {
  std::FILE* file = std::fopen("/proc/self/status", "r");
  if (file == nullptr) {
    return -1;
  }
  char line[256];
  long value = -1;
  const std::size_t length = std::strlen(field);
  while (std::fgets(line, sizeof line, file) != nullptr) {
    if (std::strncmp(line, field, length) == 0 && line[length] == ':') {
      value = std::strtol(line + length + 1, nullptr, 10);
      break;
    }
  }
  std::fclose(file);
  return value;
}

struct Figures {
  double time_s = 0.0;
  double position_error_m = 0.0;
  double heading_error_rad = 0.0;
  double speed_error_rms_rad_s = 0.0;  // over the last pattern loop (12 s)
  long rss_kb = 0;
  long peak_rss_kb = 0;
};

double wrap(double angle_rad) {
  return std::remainder(angle_rad, 2.0 * 3.14159265358979323846);
}

}  // namespace

int main(int argc, char** argv) {
  long seconds = 3600;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::string(argv[i]) == "--seconds") {
      seconds = std::strtol(argv[i + 1], nullptr, 10);
    }
  }
  if (seconds < 2) {
    std::fprintf(stderr, "usage: firmware_endurance [--seconds S >= 2]\n");
    return 2;
  }
  kiwi::control::PlantEffects effects;
  effects.rotating_frame = true;
  effects.friction = true;
  effects.current_noise = true;
  Robot robot(effects);
  using kiwi::test::StateCommandCode;
  robot.h.command(StateCommandCode::shutdown);
  robot.h.command(StateCommandCode::switch_on);
  robot.h.command(StateCommandCode::enable_operation);

  // A 12 s loop: forward while turning, sideways, diagonal back, spin, stop.
  struct Segment {
    float xi, eta, omega;
    int ms;
  };
  static constexpr Segment kPattern[] = {{0.5F, 0.0F, 0.4F, 3000},
                                         {0.0F, 0.4F, -0.3F, 2500},
                                         {-0.4F, -0.3F, 0.0F, 2500},
                                         {0.0F, 0.0F, 1.5F, 2000},
                                         {0.0F, 0.0F, 0.0F, 2000}};
  Figures one_second;
  Figures first;  // end of the first loop
  Figures last;   // end of the last loop
  bool have_first = false;
  long loop_ms = 0;
  for (const Segment& s : kPattern) {
    loop_ms += s.ms;
  }
  double speed_error_sq = 0.0;
  int segment = 0;
  int segment_ms = 0;
  const long total_ms = seconds * 1000;
  for (long ms = 1; ms <= total_ms; ++ms) {
    const Segment& now = kPattern[segment];
    if (ms % 20 == 1) {
      robot.h.twist(now.xi, now.eta, now.omega);
    }
    robot.step();
    const Eigen::Vector3d speed_error =
        robot.h.app().tick().report().wheel_speed_rad_s.cast<double>() - robot.plant.wheel_speed_rad_s();
    speed_error_sq += speed_error.squaredNorm() / 3.0;
    if (++segment_ms >= now.ms) {
      segment_ms = 0;
      segment = (segment + 1) % static_cast<int>(sizeof kPattern / sizeof kPattern[0]);
    }
    if (ms % 1000 == 0) {
      robot.forget_sent_frames();  // the test harness's record, not the firmware's memory
    }
    if (ms == 1000 || ms % loop_ms == 0) {
      Figures f;
      f.time_s = static_cast<double>(ms) * 1e-3;
      f.position_error_m = std::hypot(robot.h.app().pose().x_m - robot.true_pose().x_m,
                                      robot.h.app().pose().y_m - robot.true_pose().y_m);
      f.heading_error_rad = std::fabs(wrap(robot.h.app().pose().heading_rad - robot.true_pose().heading_rad));
      f.speed_error_rms_rad_s = std::sqrt(speed_error_sq / static_cast<double>(ms == 1000 ? 1000 : loop_ms));
      f.rss_kb = status_kb("VmRSS");
      f.peak_rss_kb = status_kb("VmHWM");
      if (ms == 1000) {
        one_second = f;
      } else {
        speed_error_sq = 0.0;
        if (!have_first) {
          first = f;
          have_first = true;
        }
        last = f;
      }
      if (robot.h.app().faults() != 0) {
        std::printf("firmware_endurance: FAIL: faults 0x%04x at %.0f s\n", robot.h.app().faults(), f.time_s);
        return 1;
      }
    }
  }
  const double path_m = std::hypot(robot.true_pose().x_m, robot.true_pose().y_m);
  std::printf("firmware_endurance: %ld s simulated at 1 kHz (%ld ticks), state %u, faults 0x%04x\n", seconds,
              total_ms, static_cast<unsigned>(robot.h.app().state()), robot.h.app().faults());
  if (!have_first) {
    std::printf("firmware_endurance: FAIL: shorter than one pattern loop (%ld ms)\n", loop_ms);
    return 1;
  }
  for (const Figures* f : {&one_second, &first, &last}) {
    std::printf(
        "  at %6.0f s: pose error %.6f m, heading error %.6f rad, wheel-speed estimate error %.4f rad/s RMS, "
        "RSS %ld kB, peak RSS %ld kB\n",
        f->time_s, f->position_error_m, f->heading_error_rad, f->speed_error_rms_rad_s, f->rss_kb,
        f->peak_rss_kb);
  }
  std::printf("  true pose at the end: %.3f m from the start, heading %.1f rad\n", path_m,
              robot.true_pose().heading_rad);
  // No drift: the speed estimate as good in the last loop as in the first
  // (same phase of the pattern), the odometry within 1 cm and 2 mrad of the
  // true pose after the hour (no slip in the model: only quantisation and
  // integration differences), and no memory growth after the first second.
  bool ok = true;
  const auto require = [&ok](bool condition, const char* what) {
    if (!condition) {
      std::printf("firmware_endurance: FAIL: %s\n", what);
      ok = false;
    }
  };
  require(robot.h.app().faults() == 0, "a fault latched");
  require(last.speed_error_rms_rad_s < 1.5 * first.speed_error_rms_rad_s + 0.01,
          "wheel-speed estimate error grew");
  require(last.position_error_m < 0.01 && last.heading_error_rad < 0.002, "odometry drifted");
#if KIWI_UNDER_ASAN
  // ASan keeps freed blocks in a quarantine (up to 256 MB) and its own
  // bookkeeping grows the RSS; a leak is LeakSanitizer's to report at exit.
  std::printf("firmware_endurance: RSS check skipped under AddressSanitizer (LeakSanitizer checks leaks)\n");
#else
  require(last.rss_kb <= one_second.rss_kb + 64 && last.peak_rss_kb <= one_second.peak_rss_kb + 64,
          "memory grew");
#endif
  return ok ? 0 : 1;
}
