"""What the HIL tests of `kiwidrive identify` share (identify_hil.py,
identify_electrical_hil.py, identify_from_electrical_hil.py; run under
scripts/with-vcan): a robot kiwi-ident never sees, kiwi-fw + kiwi-plant in
lock-step at a given tick with the user's hands as identify's
--setup-command, identify run as a user runs it, the identified file read
back and compared with the truth (the mechanics' checks, the held-out fit),
and where the electrical test leaves its file for the next one.

The drive runs the nominal file, as a user's drive would before
identification: kiwi-ident sees only the nominal one too. Shortened for the
suite's time: --time-scale 0.75 (every run but the commissioning pulses three
quarters as long as a user's default)."""

import subprocess
import sys
import time

from hil_env import BUILD, FW, IDENT, IFACE, PARAMS, PLANT, SOURCE
from hil_processes import Processes

TIME_SCALE = 0.75
PERTURBATION_SEED = 4
# Lock-step runs slower than real time: a 600 ms run at 20 kHz is 12 000 exchanges,
# 67 s at the 178 a second measured with a build beside it (identify's default wait is 60 s).
RUN_WAIT_S = 300
# hil.identify-electrical's file, once it passed (CTest fixture hil-ident-electrical): the
# --electrical-from file of hil.identify-from-electrical.
ELECTRICAL_FILE = BUILD / "hil-ident" / "electrical.csv"
# The Coulomb friction kiwi-plant is given at every wheel (--coulomb), other than its realistic
# default (0.15 N*m), so the fit cannot have learnt the default.
PLANT_COULOMB_NM = 0.12
PLANT_VISCOUS_WHEEL = 0.002  # and its viscous wheel friction, which the model's B_Σ holds too
# Tolerances at the HIL's 1 kHz tick, in %: the (R, k_e 2 %; Θ_Σ, B_Σ,
# mass, yaw inertia 5 %; Coulomb 10 %). The fast wheel (motor 3 of seed 4
# settles lifted in 5 ticks) is held to the same tolerances.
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


def read_results(out, truth_path):
    """The identified file (values, header), the truth's values and the base file's values."""
    identified, header = read_parameters(out)
    truth, _ = read_parameters(truth_path)
    base, _ = read_parameters(PARAMS)
    return identified, header, truth, base


def hidden_truth(test):
    """The perturbed set of PERTURBATION_SEED (every wheel's R, L, k_e, Θ_Σ, B_Σ and the body off by
    20-40 %), written by `kiwi-ident simulate --perturb --truth-out` for kiwi-plant to run; removed
    with the test."""
    hidden = Processes("identify-hil-truth.")
    test.addCleanup(hidden.close)
    truth_path = hidden.work / "truth.csv"
    subprocess.run([IDENT, "simulate", "--params", PARAMS, "--perturb", str(PERTURBATION_SEED), "--truth-out",
                    truth_path, "--ideal", "--out", hidden.work / "unused.csv"], check=True,
                   stdout=subprocess.DEVNULL)
    return truth_path


def mechanical_errors(identified, header, truth):
    """(name, estimate, expected, tolerance %) of what the blocks and floor phases give: Θ_Σ, B_Σ
    (kiwi-plant's viscous wheel friction included) and the Coulomb friction of every wheel, m_r, Θ_z."""
    errors = []
    for wheel in (1, 2, 3):
        for name in ("Theta_Sigma", "B_Sigma", "coulomb"):
            key = f"{name}_{wheel}"
            estimate = header[key][1] if name == "coulomb" else identified[key]
            if name == "coulomb":
                expected = PLANT_COULOMB_NM
            elif name == "B_Sigma":
                expected = truth_value(truth, name, wheel) + truth["n_1"] * PLANT_VISCOUS_WHEEL
            else:
                expected = truth_value(truth, name, wheel)
            errors.append((key, estimate, expected, TOLERANCE_PERCENT[name]))
    errors.append(("m_r", identified["m_r"], truth["m_r"], TOLERANCE_PERCENT["m_r"]))
    errors.append(("Theta_z", header["Theta_z"][1], 0.5 * truth["m_r"] * truth["R_r"] ** 2,
                   TOLERANCE_PERCENT["Theta_z"]))
    return errors


def assert_validated(test, result):
    """kiwi-ident validate accepted the held-out motion (every output at or above 90 %)."""
    fits = [float(line.split()[-2]) for line in result.stdout.splitlines() if line.strip().endswith(" %")
            and ("wheel" in line or "current" in line)]
    test.assertTrue(fits, result.stdout)
    test.assertGreaterEqual(min(fits), 90.0)


def assert_within(test, errors):
    """Prints each (name, estimate, expected, tolerance %) with its error and fails on any beyond."""
    failed = []
    for key, estimate, expected, tolerance in errors:
        percent = 100.0 * (estimate / expected - 1.0)
        print(f"  {key:<14} identified {estimate:.6g}, true {expected:.6g}: {percent:+6.2f} % "
              f"(tolerance {tolerance:g} %)", file=sys.stderr)
        if abs(percent) > tolerance:
            failed.append(f"{key} off by {percent:+.2f} %")
    test.assertEqual([], failed)


class Robot:
    """kiwi-fw + kiwi-plant (running `plant_params`, with extra plant options) in lock-step at rate_hz."""

    def __init__(self, name, plant_params, *plant_options, rate_hz=1000):
        self.hil = Processes(f"identify-hil-{name}.")
        self.work = self.hil.work
        # The drive runs the nominal file, as a user's drive would before identification: its
        # motors are 20-40 % off the robot's (the winding check waits during excitation runs).
        fw_params = PARAMS
        subprocess.run([FW, "--params", fw_params, "--rate-hz", str(rate_hz), "--write-gains",
                        self.work / "gains.txt"], check=True, stdout=subprocess.DEVNULL)
        self.hil.start("fw", FW, "--can", IFACE, "--plant", "hil", "--params", fw_params, "--rate-hz", rate_hz,
                       "--gains", self.work / "gains.txt", "--flash", self.work / "fw.flash")
        self.plant, _ = self.hil.start("plant", PLANT, "--can", IFACE, "--params", plant_params,
                                       "--rate-hz", rate_hz, "--coulomb", PLANT_COULOMB_NM, *plant_options)
        # The user's hands: kiwi-plant lifts on SIGUSR1 and sets down on SIGUSR2.
        self.setup = self.work / "place-robot"
        self.setup.write_text("#!/bin/sh\n"
                              f"if [ \"$1\" = lifted ]; then kill -USR1 {self.plant.pid}; "
                              f"else kill -USR2 {self.plant.pid}; fi\n")
        self.setup.chmod(0o755)

    def identify(self, *options, time_scale=TIME_SCALE):
        """`kiwidrive identify` with identify's extra `options`; the result and the file it writes."""
        started = time.monotonic()
        out = self.work / "identified.csv"
        argv = [sys.executable, "-m", "kiwidrive", "--can", IFACE, "--heartbeat-timeout", "30",
                "--state-timeout", "30", "identify", "--base", PARAMS, "--out", out,
                "--capture", self.work / "capture.csv", "--kiwi-ident", IDENT, "--time-scale", time_scale,
                "--setup-command", self.setup, "--yes", "--run-wait", RUN_WAIT_S, *options]
        env = {"PYTHONPATH": str(SOURCE / "tools" / "kiwidrive"), "PYTHONDONTWRITEBYTECODE": "1"}
        result = subprocess.run([str(a) for a in argv], capture_output=True, text=True, env=env)
        self.wall_s = time.monotonic() - started
        print(f"--- kiwidrive identify ({self.wall_s:.1f} s wall, exit {result.returncode})\n"
              f"{result.stdout}{result.stderr}", file=sys.stderr)
        return result, out

    def close(self):
        self.hil.close()
