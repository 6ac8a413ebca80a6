// The closed-loop scenario of the emulated targets (firmware/images/closed_loop)
// run on the host: prints the reference trajectory the target runs are
// compared with (compare_trajectory.py), and passes or fails like them.
//   closed_loop_reference float|fixed|check-parameters
#include <cstdio>
#include <cstring>

#include "closed_loop/controllers.hpp"
#include "closed_loop/scenario.hpp"
#include "kiwi/model/parameter_file.hpp"

namespace {

class StdoutConsole final : public kiwi::hal::Console {
 public:
  void write(const char* text, std::size_t length) override { std::fwrite(text, 1, length, stdout); }
};

// Advances one count per read: deterministic, never an overrun. The host's
// real clock would make the reference depend on the machine's load.
class CountingClock final : public kiwi::hal::MonotonicClock {
 public:
  [[nodiscard]] std::uint64_t now_us() const override { return count_; }
  [[nodiscard]] std::uint32_t cycle_count() const override { return static_cast<std::uint32_t>(++count_); }

 private:
  mutable std::uint64_t count_ = 0;
};

template <typename Controller>
int run(Controller& controller) {
  StdoutConsole console;
  CountingClock clock;
  const auto result = kiwi::closed_loop::run(controller, clock, 1, console);
  std::printf("closed-loop: %s\n", result.passed ? "passed" : "FAILED");
  return result.passed ? 0 : 1;
}

// The built-in scenario parameters must be model/params/ethon-realistic.csv.
int check_parameters() {
  const auto file = kiwi::model::load_parameters(KIWI_ETHON_REALISTIC_CSV);
  const auto built_in = kiwi::closed_loop::scenario_parameters();
  int differences = 0;
  auto compare = [&differences](const char* name, double a, double b) {
    if (a != b) {
      std::printf("differs: %s file %.17g built-in %.17g\n", name, a, b);
      ++differences;
    }
  };
  compare("gear_ratio", file.gear_ratio, built_in.gear_ratio);
  compare("pitch_radius_m", file.geometry.pitch_radius_m, built_in.geometry.pitch_radius_m);
  compare("half_angle_rad", file.geometry.half_angle_rad, built_in.geometry.half_angle_rad);
  compare("wheel_radius_m", file.geometry.wheel_radius_m, built_in.geometry.wheel_radius_m);
  compare("mass_kg", file.body.mass_kg, built_in.body.mass_kg);
  compare("radius_m", file.body.radius_m, built_in.body.radius_m);
  compare("height_m", file.body.height_m, built_in.body.height_m);
  for (std::size_t w = 0; w < file.motors.size(); ++w) {
    const auto& a = file.motors[w];
    const auto& b = built_in.motors[w];
    compare("inductance_h", a.inductance_h, b.inductance_h);
    compare("resistance_ohm", a.resistance_ohm, b.resistance_ohm);
    compare("torque_constant", a.torque_constant_nm_per_a, b.torque_constant_nm_per_a);
    compare("speed_constant", a.speed_constant_v_s_per_rad, b.speed_constant_v_s_per_rad);
    compare("resultant_inertia", a.resultant_inertia_kg_m2, b.resultant_inertia_kg_m2);
    compare("resultant_damping", a.resultant_damping_nm_s_per_rad, b.resultant_damping_nm_s_per_rad);
  }
  compare("encoder_counts", file.electronics.encoder_counts_per_motor_rev,
          built_in.electronics.encoder_counts_per_motor_rev);
  compare("current_noise_a", file.electronics.current_noise_a, built_in.electronics.current_noise_a);
  compare("bus_voltage_v", file.electronics.bus_voltage_v, built_in.electronics.bus_voltage_v);
  compare("current_limit_a", file.electronics.current_limit_a, built_in.electronics.current_limit_a);
  compare("wheel_speed_limit", file.electronics.wheel_speed_limit_rad_s,
          built_in.electronics.wheel_speed_limit_rad_s);
  std::printf("scenario parameters vs %s: %d differences\n", KIWI_ETHON_REALISTIC_CSV, differences);
  return differences == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && std::strcmp(argv[1], "float") == 0) {
    auto controller = kiwi::closed_loop::make_float_controller();
    return run(controller);
  }
  if (argc == 2 && std::strcmp(argv[1], "fixed") == 0) {
    auto controller = kiwi::closed_loop::make_fixed_controller();
    return run(controller);
  }
  if (argc == 2 && std::strcmp(argv[1], "check-parameters") == 0) {
    return check_parameters();
  }
  std::fprintf(stderr, "usage: %s float|fixed|check-parameters\n", argv[0]);
  return 2;
}
