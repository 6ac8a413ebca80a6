#!/usr/bin/python3
"""HIL test of the electrical identification over CAN at the drive's PWM rate
(run under scripts/with-vcan): `kiwidrive identify --electrical-only` against
kiwi-fw and kiwi-plant in lock-step at 20 kHz, the Nucleo-G474RE's tick, where
the electrical time constant (0.11-0.24 ms on this robot) spans a few ticks and the fit
gives L as well as R and k_e.

The robot is identify_hil.py's hidden perturbed set (seed 4). R, L and k_e of
every motor must come out within the issue's 2 % of the truth; every other
value of the file is the base file's and its header says it was not
identified. Once all of that passed, the file is kept as
ELECTRICAL_FILE (build/host/hil-ident/electrical.csv; CTest fixture
hil-ident-electrical) for identify_from_electrical_hil.py, the mechanics at
1 kHz with its R, L and k_e.

Commissioning is left out (--skip-commissioning, for a robot already
commissioned): its 3.62 s of pulses are 72 400 ticks at 20 kHz, 170-250 s more
of lock-step wall time at the 290-420 exchanges a second measured here; identify_hil.py checks the wiring stop at 1 kHz. What is
left is the electrical phase, 0.9 s of motion at --time-scale 0.5 (TIME_SCALE).

usage: identify_electrical_hil.py BUILD_DIR SOURCE_DIR
"""

import shutil
import sys
import time
import unittest

from identify_robot import ELECTRICAL_FILE, Robot, assert_within, hidden_truth, read_results, truth_value

RATE_HZ = 20000
# Half a user's run lengths, for the suite's time: 0.9 s of motion (18 000 lock-step
# ticks) and about as many ticks again for the download (three CAN frames a sample).
TIME_SCALE = 0.5
TOLERANCE_PERCENT = 2.0  # the issue's, for R, L and k_e


class ElectricalIdentificationOverCan(unittest.TestCase):
    def test_r_l_and_k_e_of_a_hidden_robot_at_the_pwm_rate(self):
        started = time.monotonic()
        ELECTRICAL_FILE.unlink(missing_ok=True)  # an earlier run's file is no fixture of this one
        truth_path = hidden_truth(self)
        robot = Robot("electrical", truth_path, rate_hz=RATE_HZ)
        self.addCleanup(robot.close)
        result, out = robot.identify("--tick-us", 1e6 / RATE_HZ, "--electrical-only", "--skip-commissioning",
                                      time_scale=TIME_SCALE)
        self.assertEqual(0, result.returncode, result.stdout + result.stderr)
        self.assertIn("does not check the wiring", result.stdout)
        self.assertIn("validation: not run", result.stdout)
        identified, header, truth, base = read_results(out, truth_path)
        errors = []
        for wheel in (1, 2, 3):
            for name in ("R", "L", "k_m_e"):
                key = f"{name}_{wheel}"
                self.assertEqual("identified", header[key][0], header[key][2])
                errors.append((key, identified[key], truth_value(truth, name, wheel), TOLERANCE_PERCENT))
            for name in ("Theta_Sigma", "B_Sigma"):
                key = f"{name}_{wheel}"
                self.assertEqual("not identified", header[key][0], header[key][2])
                self.assertAlmostEqual(truth_value(base, name, wheel), identified[key],
                                       delta=1e-6 * truth_value(base, name, wheel))
        for name in ("m_r", "Theta_z"):
            self.assertEqual("not identified", header[name][0], header[name][2])
        for name in ("m_r", "R_r"):
            self.assertAlmostEqual(base[name], identified[name], delta=1e-6 * base[name])
        assert_within(self, errors)
        ELECTRICAL_FILE.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(out, ELECTRICAL_FILE)
        print(f"kept {out.name} as {ELECTRICAL_FILE} (hil.identify-from-electrical)", file=sys.stderr)
        print(f"hil.identify-electrical: identify {robot.wall_s:.1f} s wall, test "
              f"{time.monotonic() - started:.1f} s", file=sys.stderr)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
