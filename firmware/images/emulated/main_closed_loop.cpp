// Emulated-board closed loop: the full drive application (CiA 402 state
// machine, protocol codec, observer + controller, saturation, safety) on the
// target, with the drivetrain simulated on the target too, driven through a
// scripted motion over simulated CAN for 2.4 s at 20 kHz
// (closed_loop/scenario.hpp). Prints the sampled trajectory (compared with the
// host's by compare_trajectory.py) and the instruction counts per tick, and
// exits non-zero on any fault. KIWI_CLOSED_LOOP_FIXED selects the fixed-point
// controller (Cortex-M3) instead of the float one (Cortex-M4F).
#include <cstring>

#include "board.hpp"
#include "closed_loop/controllers.hpp"
#include "closed_loop/scenario.hpp"

namespace {

using kiwi::closed_loop::Line;
using kiwi::closed_loop::SectionStats;

using kiwi::closed_loop::kBudgetCycles;
constexpr std::uint32_t kCyclesPerUs = 170;  // the application's (simulated) clock, as on the G474

void print_stats(const char* what, const SectionStats& stats) {
  Line line;
  line.text("instructions ").text(what).text(": mean ").unsigned_integer(stats.mean());
  line.text(" worst ").unsigned_integer(stats.worst).text(" (tick ").unsigned_integer(stats.worst_tick);
  line.text(") over ").unsigned_integer(stats.samples).text(" ticks\n");
  kiwi::board::console().write(line.c_str(), line.size());
}

}  // namespace

int main() {
  kiwi::board::init();
  Line line;
  line.text("kiwidrive closed loop on ").text(kiwi::board::kDescription);
#ifdef KIWI_CLOSED_LOOP_FIXED
  auto controller = kiwi::closed_loop::make_fixed_controller();
  controller.measure_with(kiwi::board::clock());
  line.text(", fixed-point controller\n");
#else
  auto controller = kiwi::closed_loop::make_float_controller();
  line.text(", float controller\n");
#endif
  kiwi::board::console().write(line.c_str(), line.size());

  const auto result =
      kiwi::closed_loop::run(controller, kiwi::board::clock(), kCyclesPerUs, kiwi::board::console());

  print_stats("whole tick (sensors, observer, controller, saturation, safety, outputs; no CAN)",
              result.whole_tick);
  print_stats("observer alone (observe)", result.observer);
  print_stats("controller alone (control: reference, feedforward, LQR, saturation, integrator)",
              result.controller);
  print_stats("controller step (observe + control)", result.step);
  if (result.observer_core.samples > 0) {
    print_stats("observer integer core (fixed_point_observe, no float conversions)", result.observer_core);
    print_stats("controller integer core (fixed_point_control, no float conversions)",
                result.controller_core);
  }
  print_stats("CAN poll (frames in, telemetry out; outside the tick)", result.can_poll);
  line.clear();
  line.text("instructions per clock read (subtracted): ").unsigned_integer(result.clock_read_cost).text("\n");
  kiwi::board::console().write(line.c_str(), line.size());
  line.clear();
  line.text("budget: ")
      .unsigned_integer(kBudgetCycles)
      .text(" cycles per 20 kHz tick at 170 MHz; worst tick ");
  line.unsigned_integer(result.whole_tick.worst).text(" instructions = ");
  line.fixed(100.0 * static_cast<double>(result.whole_tick.worst) / kBudgetCycles, 1).text(" %, headroom ");
  line.integer(static_cast<std::int64_t>(kBudgetCycles) - static_cast<std::int64_t>(result.whole_tick.worst));
  kiwi::board::console().write(line.c_str(), line.size());
  line.clear();
  line.text(" (at 1 cycle per instruction); ")
      .unsigned_integer(result.ticks_over_budget)
      .text(" ticks over\n");
  kiwi::board::console().write(line.c_str(), line.size());

  const char* verdict = result.passed ? "closed-loop: passed\n" : "closed-loop: FAILED\n";
  kiwi::board::console().write(verdict, std::strlen(verdict));
  return result.passed ? 0 : 1;
}
