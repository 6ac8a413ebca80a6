#!/usr/bin/python3
"""HIL test of the whole identification procedure over CAN, as a user runs it
(run under scripts/with-vcan): `kiwidrive identify` against kiwi-fw in HIL mode
with kiwi-plant in lock-step. The user's hands are kiwi-plant's signals
(SIGUSR1 lifts the robot, SIGUSR2 sets it down), given to identify as its
--setup-command.

1. A robot that kiwi-ident never sees: `kiwi-ident simulate --perturb 4
   --truth-out` writes the perturbed set (every wheel's R, L, k_e, Θ_Σ, B_Σ and
   the body off by 20-40 %) and kiwi-plant runs it. The identified file must
   hold every value within the tolerances below of the truth and the held-out
   fit must pass kiwi-ident's 90 %.
2. The same robot with motor 3's leads swapped (kiwi-plant --reverse-motor 3):
   identify stops after commissioning with the fix named, exit 5, and writes
   no parameter file.
3. The excursion bound over CAN: a floor run far too strong for it (12 V
   along ξ for 3 s, `kiwidrive capture excite`) ends `excursion`, the drive
   brakes the robot to rest, and kiwi-plant's true motion (--csv) stays
   within 0.5 m of the start throughout: at 0 V it would roll on for metres.

Shortened for the suite's time: --time-scale 0.75 (every run but the
commissioning pulses three quarters as long as a user's default). The drive
runs the nominal file, as kiwi-ident sees only the nominal one (the robot,
the truth and the reading back: identify_robot.py, shared with
identify_electrical_hil.py).

usage: identify_hil.py BUILD_DIR SOURCE_DIR
"""

import csv
import math
import sys
import unittest

from hil_env import IFACE, PARAMS
import kiwidrive  # noqa: E402
from hil_processes import Processes  # noqa: E402
from identify_robot import (RUN_WAIT_S, TOLERANCE_PERCENT, Robot, assert_validated, assert_within,
                            hidden_truth, mechanical_errors, read_results, truth_value)

REST_RAD_S = 0.05  # every wheel slower than this (WheelSpeeds telemetry): at rest

# The tolerances (identify_robot.py) are the issue's. L is not identifiable at
# 1 kHz (the electrical time constant is about 0.1 ms): the file keeps the base
# file's L and says so.


class IdentifyOverCan(unittest.TestCase):
    def test_a_hidden_perturbed_robot_is_identified_within_tolerance(self):
        truth_path = hidden_truth(self)
        robot = Robot("perturbed", truth_path)
        self.addCleanup(robot.close)
        result, out = robot.identify()
        self.assertEqual(0, result.returncode, result.stdout + result.stderr)
        self.assertIn("wiring as expected", result.stdout)
        self.assertIn("kiwidrive gains upload", result.stdout)
        identified, header, truth, base = read_results(out, truth_path)
        errors = []
        for wheel in (1, 2, 3):
            for name in ("R", "k_m_e"):
                key = f"{name}_{wheel}"
                errors.append((key, identified[key], truth_value(truth, name, wheel), TOLERANCE_PERCENT[name]))
            # L: not identifiable at 1 kHz, kept from the base file and labelled so.
            self.assertEqual("not identified", header[f"L_{wheel}"][0], header[f"L_{wheel}"][2])
            self.assertAlmostEqual(truth_value(base, "L", wheel), identified[f"L_{wheel}"], delta=1e-9)
        assert_within(self, errors + mechanical_errors(identified, header, truth))
        assert_validated(self, result)

    def test_a_wiring_fault_stops_the_procedure_after_commissioning(self):
        robot = Robot("miswired", PARAMS, "--reverse-motor", 3)
        self.addCleanup(robot.close)
        result, out = robot.identify()
        self.assertEqual(5, result.returncode, result.stdout + result.stderr)
        self.assertIn("motor 3 runs backwards: swap its leads or set `motor_3_polarity = -1`", result.stdout)
        self.assertIn("nothing identified", result.stderr)
        self.assertNotIn("electrical run", result.stdout)  # no run after commissioning
        self.assertFalse(out.exists())
        self.assertFalse(out.with_name(out.name + ".candidate").exists())

    def test_a_floor_run_too_strong_for_the_bound_is_braked_to_rest_inside_it(self):
        scratch = Processes("identify-hil-excursion-truth.")
        self.addCleanup(scratch.close)
        motion_csv = scratch.work / "motion.csv"
        robot = Robot("excursion", PARAMS, "--csv", motion_csv)
        self.addCleanup(robot.close)
        network = kiwidrive.Network(IFACE)
        self.addCleanup(network.close)
        drive = network.drive(1, state_timeout_s=30, heartbeat_timeout_s=30)
        drive.wait_heartbeat()
        drive.enable("open_loop_voltage")
        drive.voltages(0.0, 0.0, 0.0)  # the keep-alive stream
        drive.capture.excite("motion", 0, 12.0, 3000, 10)
        status = drive.capture.wait_excitation(3.0 + RUN_WAIT_S)
        self.assertEqual("excursion", status["excitation"])
        self.assertTrue(drive.wait_at_rest(REST_RAD_S, RUN_WAIT_S),
                        f"the wheels still turn {RUN_WAIT_S} s after the run: {drive.telemetry.wheel_speeds_rad_s}")
        drive.disable()
        robot.hil.stop("plant")  # its motion file complete
        with open(motion_csv, encoding="utf-8") as stream:
            rows = list(csv.DictReader(stream))
        start = rows[0]
        distances_m = [math.hypot(float(r["x_m"]) - float(start["x_m"]), float(r["y_m"]) - float(start["y_m"]))
                       for r in rows]
        farthest_m = max(distances_m)
        print(f"  excursion run: farthest {farthest_m:.3f} m from the start, at rest "
              f"{distances_m[-1]:.3f} m from it", file=sys.stderr)
        self.assertGreater(farthest_m, 0.2)  # it did go out
        self.assertLess(farthest_m, 0.5)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
