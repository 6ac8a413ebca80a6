// Emulated-board application: builds the drivetrain model in float on the
// target, runs it open loop for a short while with a voltage step on motor 1,
// prints what happened over semihosting and reports the result as exit status.
#include <cmath>

#include "board.hpp"
#include "kiwi/firmware/text_buffer.hpp"
#include "kiwi/model/builtin_parameters.hpp"
#include "kiwi/model/drivetrain.hpp"

namespace {

using Line = kiwi::firmware::TextBuffer<160>;

void print(const Line& line) {
  kiwi::board::console().write(line.c_str(), line.size());
}

void print(const char* text) {
  Line line;
  print(line.text(text));
}

// A loop of exactly 2 x 100000 instructions (subs + bne): checks the board's
// claim that its counter counts instructions, whatever its clock is.
constexpr std::uint32_t kKnownLoopInstructions = 200'000;
std::uint32_t measure_known_loop() {
  const std::uint32_t start = kiwi::board::clock().cycle_count();
  std::uint32_t iterations = kKnownLoopInstructions / 2U;
  asm volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(iterations)::"cc");
  return kiwi::board::clock().cycle_count() - start;
}

}  // namespace

int main() {
  kiwi::board::init();
  Line banner;
  print(banner.text("kiwidrive: booted on ").text(kiwi::board::kDescription).text("\n"));

  const std::uint32_t known_loop = measure_known_loop();
  Line calibration;
  print(calibration.text("instruction counter: a ")
            .unsigned_integer(kKnownLoopInstructions)
            .text("-instruction loop measured ")
            .unsigned_integer(known_loop)
            .text("\n"));
  // Counter reads cost a few instructions; the CMSDK timer counts in steps of 40.
  if (known_loop < kKnownLoopInstructions || known_loop > kKnownLoopInstructions + 100U) {
    print("selftest: FAILED (the cycle counter does not count instructions)\n");
    return 1;
  }

  const auto parameters = kiwi::model::ethon_paper_parameters();
  const std::uint32_t start = kiwi::board::clock().cycle_count();
  const auto plant = kiwi::model::continuous_state_space<float>(parameters);

  // Semi-implicit Euler at 10 us: fine against the 118 us electrical time constant.
  constexpr float kStepS = 10e-6F;
  constexpr int kSteps = 20000;  // 0.2 s of simulated time
  Eigen::Matrix<float, 9, 1> x = Eigen::Matrix<float, 9, 1>::Zero();
  const Eigen::Vector3f u(12.0F, 0.0F, 0.0F);
  for (int step = 0; step < kSteps; ++step) {
    x += kStepS * (plant.a.lazyProduct(x) + plant.b.lazyProduct(u));
  }
  const std::uint32_t cycles = kiwi::board::clock().cycle_count() - start;
  const Eigen::Matrix<float, 12, 1> y = plant.c.lazyProduct(x);

  Line line;
  line.text("open loop, 12 V on motor 1 for 0.2 s: wheel speeds ");
  for (int wheel = 0; wheel < 3; ++wheel) {
    line.fixed(static_cast<double>(x(3 + wheel)), 4).text(" ");
  }
  print(line.text("rad/s\n"));
  line.clear();
  line.text("body twist xi_dot ").fixed(static_cast<double>(y(9)), 5).text(" m/s, eta_dot ");
  line.fixed(static_cast<double>(y(10)), 5).text(" m/s, omega ").fixed(static_cast<double>(y(11)), 5);
  print(line.text(" rad/s\n"));
  line.clear();
  line.integer(kSteps).text(" model steps in ").unsigned_integer(cycles).text(" instructions (");
  print(line.unsigned_integer(cycles / kSteps).text(" per step)\n"));

  // Wheel 1 is driven forward; through the body, wheels 2 and 3 follow at a
  // fraction of its speed (the paper's cross effect), equally by symmetry.
  const bool finite = x.allFinite();
  const bool plausible =
      x(3) > 0.0F && x(4) > 0.0F && x(4) < 0.5F * x(3) && std::fabs(x(4) - x(5)) < 1e-3F * x(3);
  if (!finite || !plausible) {
    print("selftest: FAILED (non-finite or implausible state)\n");
    return 1;
  }
#ifdef KIWI_SELFTEST_FORCE_FAIL
  print("selftest: deliberately failing build (KIWI_SELFTEST_FORCE_FAIL)\n");
  return 3;
#else
  print("selftest: passed\n");
  return 0;
#endif
}
