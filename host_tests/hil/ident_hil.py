#!/usr/bin/python3
"""HIL test of commissioning over CAN (run under scripts/with-vcan): kiwi-fw in
HIL mode with kiwi-plant in lock-step, the plant wired wrong (motor 3's leads
swapped, kiwi-plant --reverse-motor 3). The drive runs the commissioning
pulses itself while it records; the kiwidrive library downloads the capture
(CRC-checked, resumable) and writes the CSV; kiwi-ident commission finds the
reversed motor and names the parameter; with motor_3_polarity = -1 set over
CAN the same check finds the wiring right. Then, each on a fresh drive and
plant, the other faults kiwi-plant can be wired with: each found on its
channel, and nothing else.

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


def start_wired(name, *plant_faults):
    """A fresh drive (its own flash: no parameter of an earlier case) and a plant wired with plant_faults."""
    global network, drive
    if network is not None:
        network.close()
        network = None
    hil.stop("fw", "plant")
    start("fw", FW, "--can", IFACE, "--plant", "hil", "--params", PARAMS, "--rate-hz", 1000,
          "--gains", work / "gains.txt", "--flash", work / f"{name}.flash")
    start("plant", PLANT, "--can", IFACE, "--params", PARAMS, *plant_faults)
    network = kiwidrive.Network(IFACE)
    drive = network.drive(1, state_timeout_s=WAIT_S, heartbeat_timeout_s=WAIT_S, parameter_timeout_s=5)
    drive.wait_heartbeat()
    drive.params.write("command_timeout_ms", 500)  # the commander shares UML's one CPU


def setUpModule():
    try:
        subprocess.run([FW, "--params", PARAMS, "--rate-hz", "1000", "--write-gains", work / "gains.txt"],
                       check=True, stdout=subprocess.DEVNULL)
        start_wired("motor-3-reversed", "--reverse-motor", 3)
    except BaseException:
        tearDownModule()
        raise


def tearDownModule():
    if network is not None:
        network.close()
    hil.close()


def commission(name):
    """Runs the pulses, downloads the capture (of pulses the drive stopped, too), returns how the
    pulses ended, the capture and kiwi-ident commission's result."""
    started = time.monotonic()
    drive.enable("open_loop_voltage")
    try:
        drive.voltages(0.0, 0.0, 0.0)  # the keep-alive stream: the command timeout applies
        drive.capture.excite("pulses", 0, 6.0, PULSES_MS)
        status = drive.capture.wait_excitation(WAIT_S)
    finally:
        if drive.state == "operation_enabled":  # a drive that stopped the pulses stays in fault
            drive.disable()
    if status["excitation"] not in ("done", "fault"):
        raise AssertionError(f"the pulses ended {status['excitation']}: {status}")
    faults = drive.faults
    capture = drive.capture.download(timeout_s=WAIT_S)
    path = work / f"{name}.csv"
    capture.write_csv(path, "commissioning", 1e-3, comments=[f"ident_hil.py {name}"])
    print(f"  [{name}: {len(capture)} samples, {drive.capture.requests} requests, "
          f"{drive.capture.ignored_frames} frames ignored, {time.monotonic() - started:.1f} s wall]",
          file=sys.stderr)
    ended = status["excitation"] + (f" ({', '.join(faults)})" if faults else "")
    return ended, capture, subprocess.run([IDENT, "commission", path, "--base", PARAMS], capture_output=True,
                                          text=True)


class CommissioningOverCan(unittest.TestCase):
    def test_a_reversed_motor_is_found_named_and_corrected_by_its_parameter(self):
        ended, capture, result = commission("miswired")
        self.assertEqual("done", ended)
        self.assertEqual(PULSES_MS, len(capture))
        self.assertEqual(4, result.returncode, result.stdout + result.stderr)
        self.assertIn("motor 3 runs backwards: swap its leads or set `motor_3_polarity = -1`", result.stdout)
        self.assertEqual(1, result.stdout.count("  - "), result.stdout)  # that fault and no other

        drive.params.write("motor_3_polarity", -1)
        ended, _, result = commission("corrected")
        self.assertEqual("done", ended)
        self.assertEqual(0, result.returncode, result.stdout + result.stderr)
        self.assertIn("wiring as expected", result.stdout)

    def test_every_other_wiring_fault_is_found_on_its_channel_and_nothing_else(self):
        # The drive's own open-circuit check stops the pulse into the open winding (20 ms): the
        # samples recorded up to then name the motor.
        cases = [
            ("encoder-1-reversed", ["--reverse-encoder", 1], "done",
             "encoder 1 counts backwards: swap its A and B lines or set `encoder_1_direction = -1`"),
            ("motors-1-2-swapped", ["--swap-motors", "1,2"], "done",
             "motors 1 and 2 are swapped: channel 1 drives the wheel of encoder 2"),
            ("encoder-2-dead", ["--dead-encoder", 2], "done", "encoder 2 gives no counts"),
            ("motor-3-open", ["--open-lead", 3], "fault (motor_open_circuit)", "motor 3 draws no current at 6 V"),
        ]
        for name, plant_faults, how_ended, finding in cases:
            with self.subTest(name):
                start_wired(name, *plant_faults)
                ended, _, result = commission(name)
                self.assertEqual(how_ended, ended)
                self.assertEqual(4, result.returncode, result.stdout + result.stderr)
                self.assertIn(finding, result.stdout)
                self.assertEqual(1, result.stdout.count("  - "), result.stdout)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
