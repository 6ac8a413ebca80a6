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

Shortened for the suite's time: --time-scale 0.75 (every run but the
commissioning pulses three quarters as long as a user's default). The drive
runs the nominal file, as kiwi-ident sees only the nominal one (the robot,
the truth and the reading back: identify_robot.py, shared with
identify_electrical_hil.py).

usage: identify_hil.py BUILD_DIR SOURCE_DIR
"""

import sys
import unittest

from hil_env import PARAMS
from identify_robot import Robot, assert_within, hidden_truth, read_results, truth_value

PLANT_COULOMB_NM = 0.15  # kiwi-plant's realistic Coulomb friction at the wheel (PlantEffects)
PLANT_VISCOUS_WHEEL = 0.002  # and its viscous wheel friction, which the model's B_Σ holds too
# Tolerances at the HIL's 1 kHz tick, in %: the (R, k_e 2 %; Θ_Σ, B_Σ,
# mass, yaw inertia 5 %; Coulomb 10 %). L is not identifiable at 1 kHz (the
# electrical time constant is about 0.1 ms): the file keeps the base file's L
# and says so. The fast wheel (motor 3 of seed 4 settles lifted in 5 ticks)
# is held to the same tolerances.
TOLERANCE_PERCENT = {"R": 2.0, "k_m_e": 2.0, "Theta_Sigma": 5.0, "B_Sigma": 5.0, "m_r": 5.0, "Theta_z": 5.0,
                     "coulomb": 10.0}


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
            for name in ("R", "k_m_e", "Theta_Sigma", "B_Sigma", "coulomb"):
                key = f"{name}_{wheel}"
                estimate = header[key][1] if name == "coulomb" else identified[key]
                if name == "coulomb":
                    expected = PLANT_COULOMB_NM
                elif name == "B_Sigma":
                    expected = truth_value(truth, name, wheel) + truth["n_1"] * PLANT_VISCOUS_WHEEL
                else:
                    expected = truth_value(truth, name, wheel)
                errors.append((key, estimate, expected, TOLERANCE_PERCENT[name]))
            # L: not identifiable at 1 kHz, kept from the base file and labelled so.
            self.assertEqual("not identified", header[f"L_{wheel}"][0], header[f"L_{wheel}"][2])
            self.assertAlmostEqual(truth_value(base, "L", wheel), identified[f"L_{wheel}"], delta=1e-9)
        errors.append(("m_r", identified["m_r"], truth["m_r"], TOLERANCE_PERCENT["m_r"]))
        errors.append(("Theta_z", header["Theta_z"][1], 0.5 * truth["m_r"] * truth["R_r"] ** 2,
                       TOLERANCE_PERCENT["Theta_z"]))
        assert_within(self, errors)
        # kiwi-ident validate accepted the held-out motion (every output at or above 90 %).
        fits = [float(line.split()[-2]) for line in result.stdout.splitlines() if line.strip().endswith(" %")
                and ("wheel" in line or "current" in line)]
        self.assertTrue(fits, result.stdout)
        self.assertGreaterEqual(min(fits), 90.0)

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


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
