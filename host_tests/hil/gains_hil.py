#!/usr/bin/python3
"""HIL test of retuning over CAN (run under scripts/with-vcan): kiwi-gains
designs a gain set from a parameter file this test perturbs (R, L, k_e,
Θ_Σ and B_Σ +30 %, a heavier body), `kiwidrive gains upload --select` puts it
into the parameter store of kiwi-fw (--plant sim), and the drive runs it from
the next enable: GainSetInUse reports the uploaded set's CRC-32, the robot
follows a twist on it, and the set survives a restart. A corrupted upload
(one byte flipped, the CRC of the original) and gains for another rate are
refused with their reasons and counted, and never replace the stored set.

usage: gains_hil.py BUILD_DIR SOURCE_DIR
"""

import os
import subprocess
import sys
import time
import unittest

from hil_env import FW, GAINS, IFACE, PARAMS, SOURCE
import kiwidrive  # noqa: E402
from kiwidrive import gains  # noqa: E402
from hil_processes import Processes  # noqa: E402

RATE_HZ = 1000
WAIT_S = 60.0  # bound on any wait: UML's one CPU runs the drive and this
PERTURBED = {"R": 1.3, "L": 1.3, "k_m_e": 1.3, "k_m_t": 1.3, "Theta_Sigma": 1.3, "B_Sigma": 1.3, "m_r": 1.25}
hil = Processes("gains-hil.")
work = hil.work
network = drive = fw = None


def perturbed_file(path):
    """The shipped file with PERTURBED's values scaled."""
    lines = []
    for line in PARAMS.read_text(encoding="utf-8").splitlines():
        fields = line.split(",")
        if not line.startswith("#") and fields[0] in PERTURBED:
            fields[1] = f"{float(fields[1]) * PERTURBED[fields[0]]:.6g}"
        lines.append(",".join(fields))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def start_fw():
    global network, drive, fw
    fw, _ = hil.start("fw", FW, "--can", IFACE, "--plant", "sim", "--params", PARAMS, "--rate-hz", RATE_HZ,
                      "--gains", work / "nominal.txt", "--flash", work / "fw.flash")
    network = kiwidrive.Network(IFACE)
    drive = network.drive(1, state_timeout_s=WAIT_S, heartbeat_timeout_s=WAIT_S, parameter_timeout_s=5)
    drive.gains.timeout_s = 5.0
    drive.wait_heartbeat()
    drive.params.write("command_timeout_ms", 500)  # the commander shares UML's one CPU
    # Its real-time tick shares UML's one CPU: when the host stalls UML, a tick
    # is charged the stall (CI's run of 4b773e7 latched tick_overrun before the
    # first enable). Late ticks are expected here, not a fault to test; one
    # latched before this write is cleared.
    drive.params.write("overrun_trip_count", 1000)
    drive.fault_reset()


def stop_fw():
    global network, fw
    if network is not None:
        network.close()
        network = None
    if fw is not None:
        fw.terminate()
        fw.wait(10)
        fw = None


def kiwidrive_cli(*argv):
    env = dict(os.environ, PYTHONPATH=str(SOURCE / "tools" / "kiwidrive"))
    return subprocess.run([sys.executable, "-m", "kiwidrive", "--can", IFACE, "--node-id", "1",
                           "--state-timeout", str(WAIT_S), *map(str, argv)],
                          env=env, capture_output=True, text=True, timeout=5 * WAIT_S)


def run(*argv):
    subprocess.run([str(a) for a in argv], check=True, stdout=subprocess.DEVNULL)


def setUpModule():
    try:
        perturbed_file(work / "perturbed.csv")
        run(GAINS, "--params", PARAMS, "--rate", RATE_HZ, "--gain-file", work / "nominal.txt")
        # The one documented step's first half (docs/identification.md).
        run(GAINS, "--params", work / "perturbed.csv", "--rate", RATE_HZ, "--gain-file", work / "g.txt")
        run(GAINS, "--params", work / "perturbed.csv", "--rate", 2 * RATE_HZ, "--gain-file", work / "g-2khz.txt")
        start_fw()
    except BaseException:
        tearDownModule()
        raise


def tearDownModule():
    stop_fw()
    hil.close()


class T1Retune(unittest.TestCase):
    def test_1_upload_select_and_run(self):
        payload = gains.payload(gains.read_gain_file(work / "g.txt"))
        result = kiwidrive_cli("gains", "upload", work / "g.txt", "--select")
        print(result.stdout, result.stderr, file=sys.stderr)
        self.assertEqual(result.returncode, 0)
        self.assertIn("stored in slot 3", result.stdout)
        status = drive.gains.status()
        self.assertEqual(status["state"], "stored")
        self.assertTrue(status["stored"])
        self.assertEqual(drive.params.read("gain_set"), gains.SLOT)
        before = drive.gains.in_use()
        self.assertFalse(before["uploaded"])  # stored, not yet running

        drive.enable("twist")
        try:
            in_use = drive.gains.in_use()
            self.assertTrue(in_use["uploaded"])
            self.assertEqual(in_use["gain_set"], gains.SLOT)
            self.assertEqual(in_use["payload_crc"], gains.zlib.crc32(payload))
            drive.twist(0.2, 0.0, 0.0)
            deadline = time.monotonic() + WAIT_S
            xi = 0.0
            while time.monotonic() < deadline:
                time.sleep(0.2)
                twist = drive.telemetry.twist
                xi = twist[0] if twist is not None else 0.0
                if abs(xi - 0.2) < 0.02:
                    break
            self.assertAlmostEqual(xi, 0.2, delta=0.02, msg="the robot does not follow the twist on the uploaded set")
        finally:
            drive.disable()

    def test_2_refused_uploads_leave_the_stored_set(self):
        stored_crc = drive.gains.in_use()["payload_crc"]
        payload = bytearray(gains.payload(gains.read_gain_file(work / "g.txt")))
        original_crc = gains.zlib.crc32(bytes(payload))
        refused_before = drive.gains.status()["refused_count"]
        payload[500] ^= 0x04  # corrupted on the way: the CRC is the original's
        begin = drive.gains._ask("begin", slot=gains.SLOT, size_bytes=len(payload), crc32=original_crc)
        self.assertEqual(begin["state"], "receiving")
        for index in range((len(payload) + 5) // 6):
            chunk = bytes(payload[index * 6:index * 6 + 6]).ljust(6, b"\0")
            drive.network.send("GainUploadData", 1, frame_index=index, **{f"byte_{i}": chunk[i] for i in range(6)})
            if index % gains.WINDOW_FRAMES == gains.WINDOW_FRAMES - 1:
                drive.gains.status()  # paces the frames as upload() does
        status = drive.gains._ask("commit")
        self.assertEqual(status["state"], "refused")
        self.assertEqual(status["reason"], "crc_mismatch")

        with self.assertRaises(kiwidrive.GainUploadError) as refused:
            drive.gains.upload_file(work / "g-2khz.txt")
        self.assertEqual(refused.exception.reason, "rate_mismatch")
        self.assertIn("--rate", str(refused.exception))

        status = drive.gains.status()
        self.assertEqual(status["refused_count"], (refused_before + 2) % 256)
        self.assertTrue(status["stored"])
        drive.enable("twist")
        try:
            self.assertEqual(drive.gains.in_use()["payload_crc"], stored_crc)
        finally:
            drive.disable()

    def test_3_the_set_survives_a_restart(self):
        crc = gains.zlib.crc32(gains.payload(gains.read_gain_file(work / "g.txt")))
        stop_fw()
        start_fw()
        self.assertTrue(drive.gains.status()["stored"])
        drive.enable("twist")
        try:
            in_use = drive.gains.in_use()
            self.assertTrue(in_use["uploaded"])
            self.assertEqual(in_use["payload_crc"], crc)
        finally:
            drive.disable()


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
