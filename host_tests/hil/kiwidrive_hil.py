#!/usr/bin/python3
"""HIL tests of the kiwidrive host library and CLI against kiwi-fw + kiwi-plant
on a real SocketCAN bus (run under scripts/with-vcan).

Two drives share vcan0: node 1 is kiwi-fw in HIL mode with kiwi-plant in
lock-step; node 2 is kiwi-fw with its in-process plant (--plant sim, at a 250 Hz tick
so that it leaves UML's one CPU to the lock-step pair), renumbered
from 1 to 2 through the library before node 1 starts. Every wait is on
reported drive state or frames, bounded generously for a loaded machine.

usage: kiwidrive_hil.py BUILD_DIR SOURCE_DIR [TEST CLASS ...]
"""

import contextlib
import io
import re
import subprocess
import sys
import time
import unittest

from hil_env import FW, IFACE, PARAMS, PLANT
import kiwidrive  # noqa: E402
from hil_processes import Processes  # noqa: E402
from kiwidrive import cli  # noqa: E402

WAIT_S = 30.0  # bound on any wait for the drive: UML's one CPU runs two drives, a plant and this
hil = Processes("kiwidrive-hil.")
work = hil.work
start = hil.start


def start_drive(name, plant, rate_hz=1000):
    """kiwi-fw; returns once it reports its socket open and parameters loaded."""
    process, log = start(name, FW, "--can", IFACE, "--plant", plant, "--params", PARAMS, "--rate-hz", rate_hz,
                         "--gains", work / f"gains-{rate_hz}.txt", "--flash", work / f"{name}.flash")
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        log.seek(0)
        if "kiwi-fw: node" in log.read():
            return process
        if process.poll() is not None:
            break
        time.sleep(0.05)
    raise RuntimeError(f"{name} did not start: {(work / f'{name}.log').read_text()}")


def kiwidrive_cli(*argv):
    started = time.monotonic()
    try:
        return _run_cli(argv)
    finally:
        print(f"  [kiwidrive {' '.join(argv)}: {time.monotonic() - started:.1f} s wall]", file=sys.stderr)


def _run_cli(argv):
    """The CLI's main() in this process: a new Python process costs 15-30 s of
    imports over UML's hostfs. (The launcher itself is tested on the host.)"""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(["--can", IFACE, "--heartbeat-timeout", "15", "--state-timeout", "30", *argv])
    return subprocess.CompletedProcess(argv, code, out.getvalue(), err.getvalue())


def setUpModule():
    try:
        start_all()
    except BaseException:
        tearDownModule()
        raise


def start_all():
    global network, drive, second
    for rate_hz in (1000, 250):
        subprocess.run([FW, "--params", PARAMS, "--rate-hz", str(rate_hz), "--write-gains",
                        work / f"gains-{rate_hz}.txt"], check=True, stdout=subprocess.DEVNULL)
    start_drive("fw-sim", "sim", rate_hz=250)
    network = kiwidrive.Network(IFACE)
    renumbered = network.drive(1, state_timeout_s=WAIT_S, heartbeat_timeout_s=WAIT_S, parameter_timeout_s=5)
    renumbered.params.write("node_id", 2)
    network._detach(renumbered)
    second = network.drive(2, state_timeout_s=WAIT_S, heartbeat_timeout_s=WAIT_S, parameter_timeout_s=5)
    # Its real-time tick shares UML's one CPU: late ticks are expected here, not a fault to test.
    second.params.write("overrun_trip_count", 1000)
    second.params.save()
    start_drive("fw-hil", "hil")
    start("plant", PLANT, "--can", IFACE, "--params", PARAMS)
    drive = network.drive(1, state_timeout_s=WAIT_S, heartbeat_timeout_s=WAIT_S, parameter_timeout_s=5)
    drive.wait_heartbeat()
    # 500 ms command timeout (default 100): the commander shares UML's one CPU with
    # two drives and a plant; a scheduling gap is not what these tests are about.
    for each in (drive, second):
        each.params.write("command_timeout_ms", 500)
        # Fewer telemetry frames for this process to decode on UML's one CPU; the
        # estimated twist the tests follow stays at its 10 ms default.
        for name in ("wheel_speed_period_ms", "current_period_ms", "voltage_period_ms", "pose_period_ms"):
            each.params.write(name, 50)


network = None


def tearDownModule():
    if network is not None:
        network.close()
    hil.close()


def wait_until(predicate, what):
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.02)
    raise AssertionError(f"{what} not reached within {WAIT_S:g} s; telemetry {drive.telemetry.twist}, "
                         f"state {drive.state}, faults {drive.faults}")


def near(twist, wanted, tolerance):
    return twist is not None and all(abs(a - b) <= tolerance for a, b in zip(twist, wanted))


class T1EnableTwistTelemetry(unittest.TestCase):
    def test_commanded_twist_is_reached_reported_and_recorded(self):
        csv_path, log_path = work / "run.csv", work / "run.log"
        with drive.record(csv_path, log_path):
            drive.enable("twist")
            self.assertEqual("twist", drive.telemetry.mode)
            drive.twist(0.3, 0.1, 0.6)
            wait_until(lambda: near(drive.telemetry.twist, (0.3, 0.1, 0.6), 0.03), "the commanded twist")
            # Holding it over many command timeouts: the background stream keeps the drive enabled.
            beats = drive._heartbeat_count
            wait_until(lambda: drive._heartbeat_count >= beats + 10, "10 more heartbeats (two timeouts)")
            self.assertEqual("operation_enabled", drive.state)
            self.assertEqual([], drive.faults)
            self.assertTrue(near(drive.telemetry.twist, (0.3, 0.1, 0.6), 0.03), drive.telemetry.twist)
            snapshot = drive.telemetry
            self.assertIsNotNone(snapshot.wheel_speeds_rad_s)
            self.assertIsNotNone(snapshot.pose)
            self.assertGreater(snapshot.pose[0] ** 2 + snapshot.pose[1] ** 2, 0.0)
            drive.quick_stop()
        self.assertEqual("switch_on_disabled", drive.state)
        rows = csv_path.read_text().splitlines()
        self.assertTrue(any(",1,EstimatedTwist," in row for row in rows))
        self.assertTrue(any(" 031#" in line for line in log_path.read_text().splitlines()))  # TwistCommand node 1

    def test_silent_host_trips_command_timeout(self):
        drive.enable("twist")
        drive._stop_stream()  # what a crashed host script looks like to the drive
        wait_until(lambda: drive.state == "fault", "fault after the host fell silent")
        self.assertIn("command_timeout", drive.faults)
        drive.fault_reset()
        self.assertEqual("switch_on_disabled", drive.state)


class T2Parameters(unittest.TestCase):
    def test_backup_restore_round_trip(self):
        path = work / "backup.json"
        drive.params.write("max_linear_speed_m_s", 1.25)
        drive.params.write("stall_time_ms", 750)
        backup = drive.params.backup(path)
        self.assertEqual(1.25, backup["max_linear_speed_m_s"])
        drive.params.restore_defaults()
        self.assertEqual(1.5, drive.params.read("max_linear_speed_m_s"))
        drive.params.restore(path)
        self.assertEqual(backup, drive.params.dump())
        drive.params.write("command_timeout_ms", 500)

    def test_cli_dump_load_get_set(self):
        path = work / "cli-backup.json"
        self.assertEqual(0, kiwidrive_cli("params", "set", "stall_time_ms", "600").returncode)
        result = kiwidrive_cli("params", "dump", "--file", str(path))
        self.assertEqual(0, result.returncode, result.stderr)
        self.assertRegex(result.stdout, r"15 stall_time_ms\s+600 ms\s+\[10 \.\. 10000\]")
        self.assertEqual(0, kiwidrive_cli("params", "restore").returncode)
        self.assertEqual("500", kiwidrive_cli("params", "get", "stall_time_ms").stdout.strip())
        self.assertEqual(0, kiwidrive_cli("params", "load", str(path)).returncode)
        self.assertEqual("600", kiwidrive_cli("params", "get", "stall_time_ms").stdout.strip())


class T3TwoDrives(unittest.TestCase):
    def test_two_drives_on_one_bus(self):
        drive.enable("twist")
        second.enable("twist")
        drive.twist(0.2, 0.0, 0.0)
        second.twist(0.0, 0.0, -0.8)
        wait_until(lambda: near(drive.telemetry.twist, (0.2, 0, 0), 0.03)
                   and near(second.telemetry.twist, (0, 0, -0.8), 0.05), "both commanded twists")
        second.quick_stop()
        self.assertEqual("operation_enabled", drive.state)
        self.assertTrue(near(drive.telemetry.twist, (0.2, 0, 0), 0.03))
        drive.disable()
        self.assertEqual("ready_to_switch_on", drive.state)
        self.assertEqual(1, drive.telemetry.frames["Heartbeat"].values["hil_mode"])
        self.assertEqual(0, second.telemetry.frames["Heartbeat"].values["hil_mode"])


class T4Errors(unittest.TestCase):
    def test_no_heartbeat(self):
        with self.assertRaisesRegex(kiwidrive.NoHeartbeat,
                                    rf"no heartbeat from node 9 on {IFACE} within 1 s \(heartbeats from node id "
                                    rf"1, 2 were seen\): is it powered\? is the node id right\? is `{IFACE}` up\?"):
            network.drive(9).wait_heartbeat(timeout_s=1)
        result = kiwidrive_cli("--heartbeat-timeout", "2", "--node-id", "9", "status")
        self.assertEqual(3, result.returncode)
        self.assertIn("no heartbeat from node 9", result.stderr)

    def test_parameter_out_of_range_and_not_while_enabled(self):
        with self.assertRaises(kiwidrive.ParameterRefused) as caught:
            drive.params.write("command_timeout_ms", 5)
        self.assertEqual("out_of_range", caught.exception.status)
        self.assertIn("refused: out_of_range", str(caught.exception))
        result = kiwidrive_cli("params", "set", "command_timeout_ms", "5")
        self.assertEqual(1, result.returncode)
        self.assertIn("refused: out_of_range", result.stderr)
        drive.enable("twist")
        try:
            with self.assertRaises(kiwidrive.ParameterRefused) as caught:
                drive.params.write("gain_set", 1)
            self.assertEqual("not_while_enabled", caught.exception.status)
            self.assertEqual("operation_enabled", caught.exception.state)
        finally:
            drive.disable()

    def test_enable_in_fault_and_emergency_stop(self):
        drive.enable("twist")
        drive.emergency_stop(wait=True)
        self.assertEqual(["emergency_stop"], drive.faults)
        with self.assertRaises(kiwidrive.TransitionRefused) as caught:
            drive.enable("twist")
        self.assertIn("cannot enable in fault (faults emergency_stop): call fault_reset() first",
                      str(caught.exception))
        self.assertEqual(["emergency_stop"], caught.exception.faults)
        result = kiwidrive_cli("drive", "--twist", "0.1", "0", "0", "--for", "0.5")
        self.assertEqual(1, result.returncode)
        self.assertIn("call fault_reset() first", result.stderr)
        drive.fault_reset()
        self.assertEqual([], drive.faults)

    def test_status_screen(self):
        result = kiwidrive_cli("status", "--wait", "20")
        self.assertEqual(0, result.returncode, result.stderr)
        self.assertRegex(result.stdout, r"state     (switch_on_disabled|ready_to_switch_on) \(mode twist\)")
        for line in ("faults    none", "tick ", "counters  wrong_length", "flags     hil_mode"):
            self.assertIn(line, result.stdout)


class T5CliDrive(unittest.TestCase):
    def test_drive_for_seconds_then_stops(self):
        result = kiwidrive_cli("drive", "--twist", "0.25", "0", "0.4", "--for", "4")
        self.assertEqual(0, result.returncode, result.stderr)
        # --for is wall time and UML runs the lock-step pair below real time, so the
        # twist may still be ramping: it must be under way in the commanded direction.
        # (Reaching a twist is checked on reported state in T1EnableTwistTelemetry.)
        match = re.search(r"estimated twist ([-+]\d\.\d{3}) ([-+]\d\.\d{3}) ([-+]\d\.\d{3})", result.stdout)
        self.assertIsNotNone(match, result.stdout)
        self.assertGreater(float(match.group(1)), 0.05, result.stdout)
        self.assertGreater(float(match.group(3)), 0.05, result.stdout)
        self.assertTrue(drive.wait_for_state("switch_on_disabled"))


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"] + sys.argv[3:])
