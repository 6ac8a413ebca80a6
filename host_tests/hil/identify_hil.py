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
runs with the plant's parameter file (see Robot): kiwi-ident sees only the
nominal one.

usage: identify_hil.py BUILD_DIR SOURCE_DIR
"""

import subprocess
import sys
import time
import unittest

from hil_env import FW, IDENT, IFACE, PARAMS, PLANT, SOURCE
from hil_processes import Processes  # noqa: E402

TIME_SCALE = 0.75
PERTURBATION_SEED = 4
PLANT_COULOMB_NM = 0.15  # kiwi-plant's realistic Coulomb friction at the wheel (PlantEffects)
PLANT_VISCOUS_WHEEL = 0.002  # and its viscous wheel friction, which the model's B_Σ holds too
# Tolerances at the HIL's 1 kHz tick, in %: the (R, k_e 2 %; Θ_Σ, B_Σ,
# mass, yaw inertia 5 %; Coulomb 10 %). L is not identifiable at 1 kHz (the
# electrical time constant is about 0.1 ms): the file keeps the base file's L
# and says so. The fast wheel (motor 3 of seed 4 settles lifted in 5 ticks)
# is held to the same tolerances.
TOLERANCE_PERCENT = {"R": 2.0, "k_m_e": 2.0, "Theta_Sigma": 5.0, "B_Sigma": 5.0, "m_r": 5.0, "Theta_z": 5.0,
                     "coulomb": 10.0}


def read_parameters(path):
    """name -> value of a model/params file, and the '# identified,...' and '# not identified,...' lines."""
    values, header = {}, {}
    with open(path, encoding="utf-8") as stream:
        lines = stream.readlines()
    for line in lines:
        if line.startswith("# identified,") or line.startswith("# not identified,"):
            fields = line[2:].split(",")
            header[fields[1]] = (fields[0], float(fields[2]), line.strip())
        elif line.strip() and not line.startswith("#") and not line.startswith("name,"):
            fields = line.split(",")
            values[fields[0]] = float(fields[1])
    return values, header


def truth_value(truth, name, wheel):
    """The truth's value of a per-wheel parameter (NAME_w when the file has it, else NAME)."""
    return truth.get(f"{name}_{wheel}", truth.get(name))


class Robot:
    """kiwi-fw + kiwi-plant (running `plant_params`, with extra plant options) in lock-step."""

    def __init__(self, name, plant_params, *plant_options):
        self.hil = Processes(f"identify-hil-{name}.")
        self.work = self.hil.work
        # The drive runs the nominal file, as a user's drive would before identification: its
        # motors are 20-40 % off the robot's (the winding check waits during excitation runs).
        fw_params = PARAMS
        subprocess.run([FW, "--params", fw_params, "--rate-hz", "1000", "--write-gains", self.work / "gains.txt"],
                       check=True, stdout=subprocess.DEVNULL)
        self.hil.start("fw", FW, "--can", IFACE, "--plant", "hil", "--params", fw_params, "--rate-hz", 1000,
                       "--gains", self.work / "gains.txt", "--flash", self.work / "fw.flash")
        self.plant, _ = self.hil.start("plant", PLANT, "--can", IFACE, "--params", plant_params, *plant_options)
        # The user's hands: kiwi-plant lifts on SIGUSR1 and sets down on SIGUSR2.
        self.setup = self.work / "place-robot"
        self.setup.write_text("#!/bin/sh\n"
                              f"if [ \"$1\" = lifted ]; then kill -USR1 {self.plant.pid}; "
                              f"else kill -USR2 {self.plant.pid}; fi\n")
        self.setup.chmod(0o755)

    def identify(self):
        started = time.monotonic()
        out = self.work / "identified.csv"
        argv = [sys.executable, "-m", "kiwidrive", "--can", IFACE, "--heartbeat-timeout", "30",
                "--state-timeout", "30", "identify", "--base", PARAMS, "--out", out,
                "--capture", self.work / "capture.csv", "--kiwi-ident", IDENT, "--time-scale", TIME_SCALE,
                "--setup-command", self.setup, "--yes"]
        env = {"PYTHONPATH": str(SOURCE / "tools" / "kiwidrive"), "PYTHONDONTWRITEBYTECODE": "1"}
        result = subprocess.run([str(a) for a in argv], capture_output=True, text=True, env=env)
        print(f"--- kiwidrive identify ({time.monotonic() - started:.1f} s wall, exit {result.returncode})\n"
              f"{result.stdout}{result.stderr}", file=sys.stderr)
        return result, out

    def close(self):
        self.hil.close()


class IdentifyOverCan(unittest.TestCase):
    def test_a_hidden_perturbed_robot_is_identified_within_tolerance(self):
        hidden = Processes("identify-hil-truth.")
        self.addCleanup(hidden.close)
        truth_path = hidden.work / "truth.csv"
        subprocess.run([IDENT, "simulate", "--params", PARAMS, "--perturb", str(PERTURBATION_SEED), "--truth-out",
                        truth_path, "--ideal", "--out", hidden.work / "unused.csv"], check=True,
                       stdout=subprocess.DEVNULL)
        robot = Robot("perturbed", truth_path)
        self.addCleanup(robot.close)
        result, out = robot.identify()
        self.assertEqual(0, result.returncode, result.stdout + result.stderr)
        self.assertIn("wiring as expected", result.stdout)
        self.assertIn("kiwidrive gains upload", result.stdout)
        identified, header = read_parameters(out)
        truth, _ = read_parameters(truth_path)
        base, _ = read_parameters(PARAMS)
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
        failed = []
        for key, estimate, expected, tolerance in errors:
            percent = 100.0 * (estimate / expected - 1.0)
            print(f"  {key:<14} identified {estimate:.6g}, true {expected:.6g}: {percent:+6.2f} % "
                  f"(tolerance {tolerance:g} %)", file=sys.stderr)
            if abs(percent) > tolerance:
                failed.append(f"{key} off by {percent:+.2f} %")
        self.assertEqual([], failed)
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
