#!/usr/bin/python3
"""HIL test of commissioning over CAN (run under scripts/with-vcan): kiwi-fw in
HIL mode with kiwi-plant in lock-step, the plant wired wrong (motor 3's leads
swapped, kiwi-plant --reverse-motor 3). The drive runs the commissioning
pulses itself while it records; the kiwidrive library downloads the capture
(CRC-checked, resumable) and writes the CSV; kiwi-ident commission finds the
reversed motor and names the parameter; with motor_3_polarity = -1 set over
CAN the same check finds the wiring right.

usage: ident_hil.py BUILD_DIR SOURCE_DIR
"""

import subprocess
import sys
import time
import unittest

from hil_env import FW, IDENT, IFACE, PARAMS, PLANT
import kiwidrive  # noqa: E402
from hil_processes import Processes  # noqa: E402

WAIT_S = 60.0  # bound on any wait: UML's one CPU runs the drive, the plant and this
PULSES_MS = 3620  # ident's commissioning schedule at 1 ms a sample (docs/protocol.md)
hil = Processes("ident-hil.")
work = hil.work
start = hil.start
network = drive = None


def setUpModule():
    global network, drive
    try:
        subprocess.run([FW, "--params", PARAMS, "--rate-hz", "1000", "--write-gains", work / "gains.txt"],
                       check=True, stdout=subprocess.DEVNULL)
        start("fw", FW, "--can", IFACE, "--plant", "hil", "--params", PARAMS, "--rate-hz", 1000,
              "--gains", work / "gains.txt", "--flash", work / "fw.flash")
        start("plant", PLANT, "--can", IFACE, "--params", PARAMS, "--reverse-motor", 3)
        network = kiwidrive.Network(IFACE)
        drive = network.drive(1, state_timeout_s=WAIT_S, heartbeat_timeout_s=WAIT_S, parameter_timeout_s=5)
        drive.wait_heartbeat()
        drive.params.write("command_timeout_ms", 500)  # the commander shares UML's one CPU
    except BaseException:
        tearDownModule()
        raise


def tearDownModule():
    if network is not None:
        network.close()
    hil.close()


def commission(name):
    """Runs the pulses, downloads the capture, returns kiwi-ident commission's result."""
    started = time.monotonic()
    drive.enable("open_loop_voltage")
    try:
        drive.voltages(0.0, 0.0, 0.0)  # the keep-alive stream: the command timeout applies
        drive.capture.excite("pulses", 0, 6.0, PULSES_MS)
        status = drive.capture.wait_excitation(WAIT_S)
    finally:
        drive.disable()
    if status["excitation"] != "done":
        raise AssertionError(f"the pulses ended {status['excitation']}: {status}")
    capture = drive.capture.download(timeout_s=WAIT_S)
    path = work / f"{name}.csv"
    capture.write_csv(path, "commissioning", 1e-3, comments=[f"ident_hil.py {name}"])
    print(f"  [{name}: {len(capture)} samples, {drive.capture.requests} requests, "
          f"{drive.capture.ignored_frames} frames ignored, {time.monotonic() - started:.1f} s wall]",
          file=sys.stderr)
    return capture, subprocess.run([IDENT, "commission", path, "--base", PARAMS], capture_output=True, text=True)


class CommissioningOverCan(unittest.TestCase):
    def test_a_reversed_motor_is_found_named_and_corrected_by_its_parameter(self):
        capture, result = commission("miswired")
        self.assertEqual(PULSES_MS, len(capture))
        self.assertEqual(4, result.returncode, result.stdout + result.stderr)
        self.assertIn("motor 3 runs backwards: swap its leads or set `motor_3_polarity = -1`", result.stdout)
        self.assertEqual(1, result.stdout.count("  - "), result.stdout)  # that fault and no other

        drive.params.write("motor_3_polarity", -1)
        _, result = commission("corrected")
        self.assertEqual(0, result.returncode, result.stdout + result.stderr)
        self.assertIn("wiring as expected", result.stdout)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
