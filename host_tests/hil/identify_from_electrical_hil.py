#!/usr/bin/python3
"""HIL test of the mechanics at 1 kHz with the electrical constants of the
PWM rate (run under scripts/with-vcan), the user's two-step workflow of
docs/identification.md: `kiwidrive identify --electrical-from FILE
--skip-commissioning` against kiwi-fw and kiwi-plant in lock-step at kiwi-fw's
1 kHz tick, FILE being what `kiwidrive identify --electrical-only` wrote at
20 kHz: hil.identify-electrical's file, kept as ELECTRICAL_FILE once it
passed (CTest fixture hil-ident-electrical, so CTest runs that test first).

The robot is the same hidden perturbed set (seed 4). identify records no
electrical run (the capture holds the blocks, floor and validation phases
alone) and passes the file to `kiwi-ident fit --electrical-from`: R, L and
k_e of every motor must be exactly the file's (its '# identified' values and
standard errors, which kiwi-ident reads) and the header must say they came
from it; Θ_Σ, B_Σ, the Coulomb friction, m_r and Θ_z are held to
identify_hil.py's tolerances of the truth and the held-out fit to 90 %
(identify_robot.py's checks, shared with it).

Commissioning is left out (--skip-commissioning: identify_hil.py checks the
wiring stop); what is left is five runs, 8.1 s of motion at --time-scale 0.75
(identify_robot.TIME_SCALE, as identify_hil.py). At 0.5 the fit refused the
floor phase (wheel 1 above 2 rad/s in only 6.5 % of the ticks).

usage: identify_from_electrical_hil.py BUILD_DIR SOURCE_DIR
"""

import sys
import time
import unittest

from identify_robot import (ELECTRICAL_FILE, Robot, assert_validated, assert_within, hidden_truth,
                            mechanical_errors, read_parameters, read_results)


def stated(header, key):
    """VALUE,STANDARD_ERROR,UNIT of KEY's '# identified' line, as written."""
    return header[key][2].split(",")[2:5]


class MechanicsWithTheElectricalFileOverCan(unittest.TestCase):
    def assert_taken_from_the_file(self, out):
        """R, L, k_e of every motor in `out` exactly ELECTRICAL_FILE's, and said to be: its
        '# identified' line (value, standard error, unit: what kiwi-ident reads) as written, the
        model's value that line's, and the file's own NAME,VALUE row that value to its six digits."""
        identified, header = read_parameters(out)
        rows, electrical = read_parameters(ELECTRICAL_FILE)
        self.assertIn(f"# R, L and k_e per motor are those of {ELECTRICAL_FILE};", out.read_text())
        for wheel in (1, 2, 3):
            for name in ("R", "L", "k_m_e"):
                key = f"{name}_{wheel}"
                line = header[key][2]
                self.assertEqual("identified", electrical[key][0], electrical[key][2])
                self.assertEqual("identified", header[key][0], line)
                self.assertTrue(line.endswith(f",from {ELECTRICAL_FILE} (kiwi-ident fit --electrical-only)"),
                                line)
                self.assertEqual(stated(electrical, key), stated(header, key), f"{key}: {line}")
                self.assertEqual(electrical[key][1], identified[key], key)
                self.assertAlmostEqual(rows[key], identified[key], delta=5e-6 * abs(rows[key]),
                                       msg=f"{key}: the file's row says {rows[key]:.17g}")
                print(f"  {key:<14} {identified[key]:.6g}, the file's {electrical[key][1]:.6g}", file=sys.stderr)

    def test_the_mechanics_at_1_khz_with_the_electrical_file_of_the_pwm_rate(self):
        started = time.monotonic()
        self.assertTrue(ELECTRICAL_FILE.is_file(),
                        f"no {ELECTRICAL_FILE}: hil.identify-electrical writes it (ctest -R identify-from "
                        "runs it first, as the fixture hil-ident-electrical)")
        truth_path = hidden_truth(self)
        robot = Robot("from-electrical", truth_path)
        self.addCleanup(robot.close)
        result, out = robot.identify("--electrical-from", ELECTRICAL_FILE, "--skip-commissioning")
        self.assertEqual(0, result.returncode, result.stdout + result.stderr)
        self.assertIn("does not check the wiring", result.stdout)
        self.assertIn(f"electrical phase from {ELECTRICAL_FILE} (--electrical-from): no electrical runs",
                      result.stdout)
        self.assertNotIn("electrical run '", result.stdout)
        self.assertIn("kiwidrive gains upload", result.stdout)
        with open(robot.work / "capture.csv", encoding="utf-8") as capture:
            phases = {line.split(",")[0] for line in capture if line.strip() and not line.startswith(("#", "phase,"))}
        self.assertEqual({"blocks", "floor", "validation"}, phases)
        self.assert_taken_from_the_file(out)
        identified, header, truth, _ = read_results(out, truth_path)
        assert_within(self, mechanical_errors(identified, header, truth))
        assert_validated(self, result)
        print(f"hil.identify-from-electrical: identify {robot.wall_s:.1f} s wall, test "
              f"{time.monotonic() - started:.1f} s", file=sys.stderr)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
