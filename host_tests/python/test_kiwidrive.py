"""Unit tests of the kiwidrive host library against a simulated drive on
python-can's virtual bus (fake_drive.py). Waits are on reported drive state,
with generous limits for a loaded machine; nothing asserts wall-clock time."""

import csv
import json
import os
import subprocess
import sys
import tempfile
import time
import unittest
import unittest.mock
import uuid
from pathlib import Path

HERE = Path(__file__).resolve().parent
SOURCE = HERE.parents[1]
sys.path.insert(0, str(SOURCE / "tools" / "kiwidrive"))
sys.path.insert(0, str(HERE))

import can  # noqa: E402

import kiwidrive  # noqa: E402
from kiwidrive import protocol  # noqa: E402
from fake_drive import PARAMETER_INDEX, FakeDrive  # noqa: E402


def eventually(predicate, timeout_s=10.0):
    """Polls predicate until true or timeout_s passed (a bound for loaded machines, not a timing check)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.005)
    return predicate()


class Codec(unittest.TestCase):
    def test_twist_command_bytes_match_the_documented_layout(self):
        data = protocol.MESSAGES["TwistCommand"].encode(xi_dot_m_s=0.3, eta_dot_m_s=-0.1, omega_rad_s=0.5,
                                                        alive_counter=7)
        self.assertEqual(bytes([0x2C, 0x01, 0x9C, 0xFF, 0xF4, 0x01, 0x07]), data)

    def test_identifiers_are_base_plus_node_id(self):
        self.assertEqual(0x110 + 3, protocol.MESSAGES["Heartbeat"].frame_id(3))
        message, node = protocol.identify(0x7B5)
        self.assertEqual(("ParameterResponse", 5), (message.name, node))
        self.assertEqual((None, None), protocol.identify(0x7F0))

    def test_out_of_range_values_are_refused_before_sending(self):
        with self.assertRaisesRegex(protocol.ProtocolError, "xi_dot_m_s = 11 outside -10 .. 10 m/s"):
            protocol.MESSAGES["TwistCommand"].encode(xi_dot_m_s=11)

    def test_decode_refuses_wrong_length_and_out_of_range_raw_values(self):
        with self.assertRaisesRegex(protocol.ProtocolError, "7 data bytes, expected 8"):
            protocol.MESSAGES["Heartbeat"].decode(bytes(7))
        with self.assertRaisesRegex(protocol.ProtocolError, "state: raw 9"):
            protocol.MESSAGES["Heartbeat"].decode(bytes([9]) + bytes(7))

    def test_signed_24_bit_pose_round_trips(self):
        message = protocol.MESSAGES["OdometryPose"]
        values = message.decode(message.encode(x_m=-1.234, y_m=8000.5, heading_rad=-3.1416))
        self.assertAlmostEqual(-1.234, values["x_m"], places=6)
        self.assertAlmostEqual(8000.5, values["y_m"], places=6)
        self.assertAlmostEqual(-3.1416, values["heading_rad"], places=6)

    def test_fault_bits_decode_to_names(self):
        self.assertEqual(["command_timeout", "emergency_stop"], protocol.fault_names(1 | 1 << 9))


class WithFake(unittest.TestCase):
    node_id = 1

    def setUp(self):
        self.channel = "kiwidrive-test-" + uuid.uuid4().hex
        self.fake = FakeDrive(self.channel, node_id=self.node_id)
        self.drive = kiwidrive.Drive(channel=self.channel, interface="virtual", node_id=self.node_id,
                                     heartbeat_timeout_s=5.0, state_timeout_s=5.0)
        self.addCleanup(self.fake.close)
        self.addCleanup(self.drive.close)


class StateMachine(WithFake):
    def test_enable_walks_to_operation_enabled_and_streams_a_zero_twist(self):
        self.drive.enable("twist")
        self.assertEqual("operation_enabled", self.drive.state)
        names = [name for name, _ in self.fake.received if name == "StateCommand"]
        self.assertEqual(3, len(names))
        self.assertTrue(eventually(lambda: sum(n == "TwistCommand" for n, _ in self.fake.received) >= 5))

    def test_a_state_command_the_adapter_could_not_take_is_sent_again(self):
        bus, refused = self.drive.network.bus, []
        original_send = bus.send

        def send_refusing_first_state_command(message, timeout=None):
            if not refused and protocol.identify(message.arbitration_id)[0].name == "StateCommand":
                refused.append(message)
                raise can.CanOperationError("Could not write to serial device")
            return original_send(message, timeout)
        bus.send = send_refusing_first_state_command
        self.drive.enable("twist")
        self.assertEqual("operation_enabled", self.drive.state)
        self.assertEqual(1, len(refused))

    def test_twist_stream_keeps_the_drive_enabled_past_the_command_timeout(self):
        # 500 ms: the stream's 20 ms period with room for a starved thread on a loaded machine.
        self.drive.params.write("command_timeout_ms", 500)
        self.drive.enable("twist")
        self.drive.twist(0.3, 0.1, 0.6)
        self.assertTrue(eventually(lambda: self.drive.telemetry.twist == (0.3, 0.1, 0.6)))
        # More than two timeouts' worth of streaming, counted in frames the fake accepted.
        start = len(self.fake.received)
        self.assertTrue(eventually(lambda: len(self.fake.received) - start > 60, 30))
        self.assertEqual("operation_enabled", self.fake.state)
        self.assertEqual([], self.drive.faults)
        alive = [v["alive_counter"] for n, v in self.fake.received if n == "TwistCommand"]
        steps = {(b - a) % 256 for a, b in zip(alive, alive[1:])}
        self.assertEqual({1}, steps)

    def test_changing_the_twist_sends_the_new_value(self):
        self.drive.enable("twist")
        self.drive.twist(-0.2, 0.0, 1.0)
        self.assertTrue(eventually(lambda: self.fake.twist == (-0.2, 0.0, 1.0)))

    def test_disable_stops_the_stream_and_ends_ready_to_switch_on(self):
        self.drive.enable("twist")
        self.drive.twist(0.1, 0, 0)
        self.drive.disable()
        self.assertEqual("ready_to_switch_on", self.fake.state)
        count = sum(n == "TwistCommand" for n, _ in self.fake.received)
        self.drive.wait_for_state("ready_to_switch_on")
        self.drive.wait_for_state("ready_to_switch_on")  # two more heartbeats: time for a stray frame
        self.assertEqual(count, sum(n == "TwistCommand" for n, _ in self.fake.received))

    def test_twist_without_enable_says_what_to_do(self):
        self.drive.wait_heartbeat()
        with self.assertRaisesRegex(kiwidrive.TransitionRefused, r"need enable\('twist'\) first"):
            self.drive.twist(0.1, 0, 0)

    def test_wheel_speed_mode_streams_wheel_speed_commands(self):
        self.drive.enable("wheel_speed")
        self.drive.wheel_speeds(1.0, -2.0, 3.0)
        self.assertTrue(eventually(lambda: any(
            n == "WheelSpeedCommand" and v["wheel_speed_2_rad_s"] == -2.0 for n, v in self.fake.received)))
        with self.assertRaises(kiwidrive.TransitionRefused):
            self.drive.twist(0.1, 0, 0)

    def test_quick_stop_ends_in_switch_on_disabled(self):
        self.drive.enable("twist")
        self.drive.quick_stop()
        self.assertEqual("switch_on_disabled", self.drive.state)

    def test_emergency_stop_latches_the_fault_and_fault_reset_clears_it(self):
        self.drive.enable("twist")
        self.drive.emergency_stop(wait=True)
        self.assertEqual(["emergency_stop"], self.drive.faults)
        self.drive.fault_reset()
        self.assertEqual("switch_on_disabled", self.drive.state)
        self.drive.enable("twist")

    def test_silent_host_trips_command_timeout(self):
        self.drive.enable("twist")
        self.drive._stop_stream()
        self.assertTrue(self.drive.wait_for_state("fault", timeout_s=10))
        self.assertIn("command_timeout", self.drive.faults)

    def test_enable_in_fault_names_the_faults_and_the_remedy(self):
        self.drive.enable("twist")
        self.drive.emergency_stop(wait=True)
        with self.assertRaises(kiwidrive.TransitionRefused) as caught:
            self.drive.enable("twist")
        self.assertIn("call fault_reset() first", str(caught.exception))
        self.assertEqual("fault", caught.exception.state)
        self.assertEqual(["emergency_stop"], caught.exception.faults)

    def test_persistent_fault_makes_fault_reset_fail_with_state_and_faults(self):
        self.fake.persistent_fault = "over_current"
        self.drive.enable("twist")
        self.drive.emergency_stop(wait=True)
        self.drive.state_timeout_s = 0.5
        with self.assertRaises(kiwidrive.TransitionRefused) as caught:
            self.drive.fault_reset()
        self.assertRegex(str(caught.exception), "fault_reset did not reach switch_on_disabled .* "
                                                "the drive is in fault, faults over_current")
        self.assertEqual(["over_current"], caught.exception.faults)

    def test_enable_onto_a_missing_uploaded_gain_set_says_what_to_do(self):
        self.drive.params.write("gain_set", 3)
        self.drive.state_timeout_s = 0.5
        with self.assertRaises(kiwidrive.TransitionRefused) as caught:
            self.drive.enable("twist")
        self.assertIn("enable_operation refused: gain_set is 3, the uploaded set, and the drive holds none",
                      str(caught.exception))
        self.assertIn("write gain_set 0", str(caught.exception))
        self.assertEqual("switched_on", caught.exception.state)

    def test_a_late_answer_to_an_earlier_gain_request_is_not_taken(self):
        self.drive.wait_heartbeat()
        self.fake.late_gain_answer = True
        status = self.drive.gains.status()
        self.assertEqual("idle", status["state"])
        self.assertEqual(0, status["next_frame"])

    def test_refused_transition_reports_the_state(self):
        self.drive.wait_heartbeat()
        self.fake.ignore_state_commands = True
        self.drive.state_timeout_s = 0.5
        with self.assertRaises(kiwidrive.TransitionRefused) as caught:
            self.drive.enable("twist")
        self.assertIn("shutdown did not reach ready_to_switch_on", str(caught.exception))
        self.assertIn("the drive is in switch_on_disabled, faults none", str(caught.exception))
        self.assertEqual("switch_on_disabled", caught.exception.state)


class Telemetry(WithFake):
    def test_snapshot_has_timestamps_and_decoded_values(self):
        self.drive.wait_heartbeat()
        self.assertTrue(eventually(lambda: self.drive.telemetry.wheel_speeds_rad_s is not None))
        snapshot = self.drive.telemetry
        self.assertEqual("switch_on_disabled", snapshot.state)
        self.assertEqual((0.0, 0.0, 0.0), snapshot.twist)
        self.assertGreater(snapshot.timestamp("Heartbeat"), 0)
        self.assertEqual(3, snapshot.counters["out_of_range_count"])

    def test_frames_iterator_and_callback_see_every_frame_kind(self):
        seen = set()
        remove = self.drive.on_frame(lambda frame: seen.add(frame.name))
        names = set()
        for frame in self.drive.frames(timeout_s=5):
            names.add(frame.name)
            if {"Heartbeat", "EstimatedTwist", "WheelSpeeds"} <= names:
                break
        remove()
        self.assertLessEqual({"Heartbeat", "EstimatedTwist", "WheelSpeeds"}, names)
        self.assertLessEqual({"Heartbeat", "EstimatedTwist"}, seen)

    def test_record_writes_csv_rows_and_a_candump_log(self):
        with tempfile.TemporaryDirectory() as tmp:
            csv_path, log_path = os.path.join(tmp, "t.csv"), os.path.join(tmp, "t.log")
            with self.drive.record(csv_path, log_path) as recorder:
                self.assertTrue(eventually(lambda: recorder.frames_written > 20))
            with open(csv_path, newline="") as stream:
                rows = list(csv.DictReader(stream))
            beats = [r for r in rows if r["message"] == "Heartbeat"]
            self.assertTrue(beats)
            self.assertEqual("1", beats[0]["Heartbeat.state"])
            lines = Path(log_path).read_text().splitlines()
            # candump -L: "(seconds) channel ID#DATA", e.g. a heartbeat of node 1 on 0x111
            heartbeat = next(line for line in lines if " 111#" in line)
            self.assertRegex(heartbeat, r"^\(\d+\.\d{6}\) \S+ 111#01[0-9A-F]{14}$")


class Parameters(WithFake):
    def test_read_write_save_restore_defaults(self):
        self.drive.wait_heartbeat()
        self.assertEqual(100, self.drive.params.read("command_timeout_ms"))
        self.assertEqual(250, self.drive.params.write("command_timeout_ms", 250))
        self.assertEqual(1.25, self.drive.params.write("max_linear_speed_m_s", 1.25))
        self.drive.params.save()
        self.assertEqual(250, self.fake.flash[1])
        self.drive.params.restore_defaults()
        self.assertEqual(100, self.drive.params["command_timeout_ms"])

    def test_backup_and_restore_round_trip(self):
        self.drive.wait_heartbeat()
        self.drive.params.write("stall_time_ms", 750)
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "params.json")
            backup = self.drive.params.backup(path)
            self.assertEqual(len(protocol.PARAMETERS), len(backup))
            self.drive.params.restore_defaults()
            self.assertEqual(500, self.drive.params.read("stall_time_ms"))
            self.drive.params.restore(path)
            self.assertEqual(backup, self.drive.params.dump())
            self.assertEqual(750, json.loads(Path(path).read_text())["parameters"]["stall_time_ms"])

    def test_out_of_range_value_is_refused_with_its_status_name(self):
        self.drive.wait_heartbeat()
        with self.assertRaises(kiwidrive.ParameterRefused) as caught:
            self.drive.params.write("command_timeout_ms", 5)
        self.assertEqual("out_of_range", caught.exception.status)
        self.assertIn("write command_timeout_ms = 5 refused: out_of_range", str(caught.exception))
        self.assertEqual("switch_on_disabled", caught.exception.state)

    def test_write_while_enabled_is_refused_not_while_enabled(self):
        self.drive.enable("twist")
        with self.assertRaisesRegex(kiwidrive.ParameterRefused, r"not_while_enabled \(disable the drive first\)"):
            self.drive.params.write("gain_set", 1)

    def test_a_request_the_adapter_could_not_take_is_sent_again(self):
        # A full transmit queue (a stalled serial bridge) refuses one write, as
        # python-can's slcan does with "Could not write to serial device".
        self.drive.wait_heartbeat()
        bus, refused = self.drive.network.bus, []
        original_send = bus.send

        def send_refusing_once(message, timeout=None):
            if not refused:
                refused.append(message)
                raise can.CanOperationError("Could not write to serial device")
            return original_send(message, timeout)
        bus.send = send_refusing_once
        self.assertEqual(100, self.drive.params.read("command_timeout_ms"))
        self.assertEqual(1, len(refused))

    def test_a_bus_that_takes_no_request_says_so(self):
        self.drive.wait_heartbeat()

        def send_refusing(message, timeout=None):
            raise can.CanOperationError("Could not write to serial device")
        self.drive.network.bus.send = send_refusing
        self.drive.parameter_timeout_s = 0.05
        with self.assertRaisesRegex(kiwidrive.BusError, "ParameterRequest to node 1 failed.*is the bus up"):
            self.drive.params.read("command_timeout_ms")

    def test_unknown_name_fails_before_anything_is_sent(self):
        with self.assertRaisesRegex(protocol.ProtocolError, "no parameter 'speed'"):
            self.drive.params.read("speed")


class Capture(WithFake):
    """drive.capture against the fake drive's capture buffer (fake_drive.py)."""

    SAMPLES = [(1000 + k, -2000, 3, k * 7 - 500, 250, -125, k % 5, -(k % 3), 32767 - k) for k in range(300)]

    def test_download_reassembles_every_sample(self):
        self.fake.record(self.SAMPLES)
        capture = self.drive.capture.download()
        self.assertEqual(300, len(capture))
        voltage, current, increment = capture.samples[10]
        self.assertEqual([1.010, -2.0, 0.003], voltage)
        self.assertEqual([-0.43, 0.25, -0.125], current)
        self.assertEqual([0, -1, 32757], increment)
        self.assertEqual(0, self.drive.capture.ignored_frames)

    def test_a_lost_frame_is_asked_for_again_from_where_it_was_lost(self):
        self.fake.record(self.SAMPLES)
        self.fake.lose_frames = {5, 6, 400, 901}
        capture = self.drive.capture.download()
        self.assertEqual(self.SAMPLES[1][0] / 1000.0, capture.samples[1][0][0])
        self.assertEqual(self.SAMPLES[299][8], capture.samples[299][2][2])
        # 900 frames in windows of 64: 15 requests without a loss, at most one more for each lost frame.
        self.assertGreater(self.drive.capture.requests, 15)
        self.assertLessEqual(self.drive.capture.requests, 15 + 4)
        self.assertGreater(self.drive.capture.ignored_frames, 0)  # the resent frames it already held
        self.assertFalse(self.fake.lose_frames)

    def test_a_crc_mismatch_is_refused(self):
        self.fake.record(self.SAMPLES[:20])
        self.fake.reported_crc = 0x12345678
        with self.assertRaisesRegex(kiwidrive.CaptureError, "CRC"):
            self.drive.capture.download()

    def test_no_capture_says_so(self):
        with self.assertRaisesRegex(kiwidrive.CaptureError, "no capture"):
            self.drive.capture.download()

    def test_the_capture_is_written_as_kiwi_ident_reads_it(self):
        self.fake.record(self.SAMPLES[:3])
        capture = self.drive.capture.download()
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "capture.csv")
            capture.write_csv(path, "electrical", 50e-6, comments=["downloaded"])
            capture.write_csv(path, "blocks", 1e-3, append=True)
            lines = Path(path).read_text().splitlines()
        self.assertEqual("# downloaded", lines[0])
        self.assertEqual(kiwidrive.capture.CSV_HEADER, lines[1])
        self.assertEqual("electrical,5e-05,1,-2,0.003,-0.5,0.25,-0.125,0,0,32767", lines[2])
        self.assertTrue(lines[5].startswith("blocks,0.001,1,-2,"))
        self.assertEqual(8, len(lines))


class Errors(unittest.TestCase):
    def test_no_heartbeat_asks_the_three_questions(self):
        channel = "kiwidrive-test-" + uuid.uuid4().hex
        with kiwidrive.Drive(channel=channel, interface="virtual", node_id=4) as drive:
            with self.assertRaises(kiwidrive.NoHeartbeat) as caught:
                drive.wait_heartbeat(timeout_s=0.3)
        self.assertEqual(f"no heartbeat from node 4 on {channel} within 0.3 s: is it powered? "
                         f"is the node id right? is `{channel}` up? Then the CAN cable, its 120 Ohm "
                         "termination at both ends, and the bitrate (1 Mbit/s by default)", str(caught.exception))
        self.assertIsNone(caught.exception.state)

    def test_no_heartbeat_names_the_nodes_that_were_heard(self):
        channel = "kiwidrive-test-" + uuid.uuid4().hex
        fake = FakeDrive(channel, node_id=2)
        self.addCleanup(fake.close)
        with kiwidrive.Network(channel, interface="virtual") as network:
            self.assertTrue(eventually(lambda: 2 in network.heartbeat_nodes))
            with self.assertRaisesRegex(kiwidrive.NoHeartbeat, r"heartbeats from node id 2 were seen"):
                network.drive(5).wait_heartbeat(timeout_s=0.2)

    def test_unopenable_socketcan_interface_says_to_check_it(self):
        # Either the interface is missing or the kernel has no CAN at all: both say what to check.
        with self.assertRaisesRegex(kiwidrive.BusError, r"cannot open socketcan channel nocan7: .*; "
                                    r"(is `nocan7` up \(ip link show nocan7\)\?|this kernel has no SocketCAN)"):
            kiwidrive.Drive(channel="nocan7")


class TwoDrives(unittest.TestCase):
    def test_two_drives_on_one_bus_are_commanded_independently(self):
        channel = "kiwidrive-test-" + uuid.uuid4().hex
        fakes = [FakeDrive(channel, node_id=n) for n in (1, 2)]
        for fake in fakes:
            self.addCleanup(fake.close)
        with kiwidrive.Network(channel, interface="virtual") as network:
            left, right = network.drive(1, state_timeout_s=5), network.drive(2, state_timeout_s=5)
            right.wait_heartbeat()
            right.params.write("stall_time_ms", 800)
            self.assertEqual(500, fakes[0].params[15])
            self.assertEqual(800, fakes[1].params[15])
            left.enable("twist")
            right.enable("twist")
            left.twist(0.2, 0, 0)
            right.twist(0, 0, -1.0)
            self.assertTrue(eventually(lambda: left.telemetry.twist == (0.2, 0, 0)
                                       and right.telemetry.twist == (0, 0, -1.0)))
            self.assertEqual((0.2, 0.0, 0.0), fakes[0].twist)
            self.assertEqual((0.0, 0.0, -1.0), fakes[1].twist)
            left.quick_stop()
            self.assertEqual("operation_enabled", right.state)


class Cli(WithFake):
    def run_cli(self, *argv):
        import contextlib
        import io
        from kiwidrive import cli
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = cli.main(["--can", self.channel, "--interface", "virtual", *argv])
        return code, out.getvalue(), err.getvalue()

    def test_every_subcommand_has_help_from_the_launcher(self):
        env = dict(os.environ, PYTHONPATH=str(SOURCE / "tools" / "kiwidrive"))
        for argv in ([], ["status"], ["monitor"], ["params"], ["params", "set"], ["drive"], ["log"]):
            result = subprocess.run([sys.executable, "-m", "kiwidrive", *argv, "--help"], capture_output=True,
                                    text=True, env=env)
            self.assertEqual(0, result.returncode, argv)
            self.assertIn("usage: kiwidrive", result.stdout)

    def test_exit_codes(self):
        env = dict(os.environ, PYTHONPATH=str(SOURCE / "tools" / "kiwidrive"))
        result = subprocess.run([sys.executable, "-m", "kiwidrive", "--can", "nocan7", "status"],
                                capture_output=True, text=True, env=env)
        self.assertEqual(4, result.returncode, result.stderr)
        self.assertIn("cannot open socketcan channel nocan7", result.stderr)
        self.assertEqual(2, subprocess.run([sys.executable, "-m", "kiwidrive", "drive"], capture_output=True,
                                           env=env).returncode)
        self.assertEqual(3, self.run_cli("--node-id", "7", "--heartbeat-timeout", "0.3", "status")[0])
        code, _, err = self.run_cli("params", "set", "command_timeout_ms", "5")
        self.assertEqual((1, True), (code, "refused: out_of_range" in err))

    def test_status_params_drive_and_log(self):
        code, out, _ = self.run_cli("status", "--wait", "5")
        self.assertEqual(0, code)
        self.assertIn("state     switch_on_disabled", out)
        self.assertIn("counters  wrong_length 0, unknown_id 0, out_of_range 3", out)
        code, out, _ = self.run_cli("monitor", "--for", "0.3", "--rate", "10")
        self.assertEqual(0, code)
        self.assertRegex(out, r"switch_on_disabled +faults none +twist \+0\.000 \+0\.000 \+0\.000")
        self.assertEqual((0, "250\n", ""), self.run_cli("params", "set", "command_timeout_ms", "250"))
        code, out, _ = self.run_cli("drive", "--twist", "0.2", "0", "0.1", "--for", "0.3")
        self.assertEqual(0, code)
        self.assertIn("estimated twist +0.200 +0.000 +0.100", out)
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "log.csv")
            code, out, _ = self.run_cli("log", "--csv", path, "--for", "0.5")
            self.assertEqual(0, code)
            self.assertIn("EstimatedTwist", Path(path).read_text())


class Identify(WithFake):
    """kiwidrive identify's orchestration against the fake drive, with kiwi-ident stood in for by
    a function that answers as the program would (its exit codes: 0, 3 refused, 4 wiring faults)."""

    def setUp(self):
        super().setUp()
        from kiwidrive import identify
        self.identify = identify
        self.work = Path(tempfile.mkdtemp(prefix="kiwidrive-identify-"))
        self.answers = {}  # kiwi-ident subcommand -> (exit code, output)
        self.ident_calls = []
        self.ident_commands = []
        self.prompts = []
        self.log = []
        # The fake counts its command timeout in wall time; this machine's load is not under test.
        self.fake.params[PARAMETER_INDEX["command_timeout_ms"]] = 1000.0

    def kiwi_ident(self, command, capture_output=True, text=True):
        sub = command[1]
        self.ident_calls.append(sub)
        self.ident_commands.append(command)
        code, output = self.answers.get(sub, (0, f"{sub}: fine"))
        if sub == "fit" and code == 0:
            Path(command[command.index("--out") + 1]).write_text("# identified,R_1,1.7,0.01,Ohm,...\n")
        return subprocess.CompletedProcess(command, code, output, "")

    def procedure(self, **options):
        settings = self.identify.Settings(base="base.csv", out=str(self.work / "identified.csv"),
                                          capture=str(self.work / "capture.csv"), run_wait_s=5.0,
                                          log=_Lines(self.log), **options)
        return self.identify.Procedure(self.drive, settings, prompt=self.prompts.append,
                                       run_program=self.kiwi_ident)

    def phases_in_capture(self):
        with open(self.work / "capture.csv", encoding="utf-8") as stream:
            rows = [line.split(",")[0] for line in stream if line[0] not in "#p"]
        return [phase for k, phase in enumerate(rows) if k == 0 or rows[k - 1] != phase]

    def test_runs_every_phase_in_order_then_fits_validates_and_writes_the_file(self):
        self.assertEqual(0, self.procedure().run())
        self.assertEqual(["pulses", "steps", "prbs", "steps", "motion", "motion", "motion", "motion"],
                         [e[0] for e in self.fake.excitations])
        self.assertEqual(["commissioning", "electrical", "blocks", "floor", "validation"], self.phases_in_capture())
        self.assertEqual(["commission", "fit", "validate"], self.ident_calls)
        # floor for commissioning, lifted for the electrical and blocks phases, floor again
        self.assertEqual(3, len(self.prompts))
        text = "\n".join(self.log)
        self.assertLess(text.index("Put the robot down"), text.index("Lift the robot"))
        self.assertLess(text.index("Lift the robot"), text.rindex("Put the robot down"))
        self.assertTrue((self.work / "identified.csv").exists())
        self.assertFalse((self.work / "identified.csv.candidate").exists())
        self.assertIn("kiwi-gains --params", text)
        self.assertIn("kiwidrive gains upload", text)
        # the keep-alive stream ran during the runs: voltage frames, and no command timeout
        self.assertTrue(any(name == "VoltageCommand" for name, _ in self.fake.received))
        self.assertEqual(0, self.fake.fault_bits)

    def test_a_wiring_fault_stops_after_commissioning_and_writes_nothing(self):
        self.answers["commission"] = (4, "commissioning: 1 wiring fault(s), fix before identifying:\n"
                                         "  - motor 3 runs backwards: swap its leads or set `motor_3_polarity = -1`")
        with self.assertRaises(self.identify.IdentifyError) as raised:
            self.procedure(yes=True).run()
        self.assertEqual(self.identify.EXIT_WIRING, raised.exception.exit_code)
        self.assertIn("nothing identified", str(raised.exception))
        self.assertIn("motor_3_polarity = -1", "\n".join(self.log))
        self.assertEqual(["pulses"], [e[0] for e in self.fake.excitations])
        self.assertEqual(["commission"], self.ident_calls)
        self.assertFalse((self.work / "identified.csv").exists())
        self.assertEqual([], self.prompts)  # --yes: printed, not asked

    def test_a_refused_fit_writes_nothing(self):
        self.answers["fit"] = (3, "refused: floor body: not identifiable; nothing written")
        with self.assertRaisesRegex(self.identify.IdentifyError, "fit was refused.*nothing written"):
            self.procedure(yes=True).run()
        self.assertFalse((self.work / "identified.csv").exists())
        self.assertNotIn("validate", self.ident_calls)

    def test_a_failed_validation_removes_the_candidate(self):
        self.answers["validate"] = (3, "validate: worst fit 71.00 % is below 90.00 %")
        with self.assertRaisesRegex(self.identify.IdentifyError, "validation failed"):
            self.procedure(yes=True).run()
        self.assertFalse((self.work / "identified.csv").exists())
        self.assertFalse((self.work / "identified.csv.candidate").exists())

    def test_a_run_ended_early_stops_with_the_option_that_fixes_it(self):
        self.fake.excite_results = ["done", "over_current"]
        with self.assertRaisesRegex(self.identify.IdentifyError, "electrical run 'steps'.*lower --electrical-v"):
            self.procedure(yes=True).run()
        self.assertEqual(["commission"], self.ident_calls)

    def test_a_fault_in_a_run_is_reported_with_its_name(self):
        self.fake.excite_results = ["fault"]
        with self.assertRaisesRegex(self.identify.IdentifyError, "over_current.*kiwidrive status"):
            self.procedure(yes=True).run()

    def test_wiring_pulses_the_drive_stopped_are_checked_for_the_motor_that_stopped_them(self):
        # The drive's open-circuit check stops a pulse into an open winding; kiwi-ident commission
        # names the motor from what was recorded up to then.
        self.fake.excite_results = ["fault"]
        self.answers["commission"] = (4, "  - motor 3 draws no current at 6 V: a motor lead is open")
        with self.assertRaises(self.identify.IdentifyError) as caught:
            self.procedure(yes=True).run()
        self.assertEqual(self.identify.EXIT_WIRING, caught.exception.exit_code)
        self.assertEqual(["commission"], self.ident_calls)
        text = "\n".join(self.log)
        self.assertIn("the drive stopped the pulses on over_current: checking the 30 samples it recorded", text)
        self.assertIn("motor 3 draws no current", text)
        self.assertEqual([], self.drive.faults)  # reset: the pulses' stop was the finding

    def test_a_fault_after_the_wiring_check_ends_the_procedure_by_its_name(self):
        self.fake.excite_results = ["done", "fault"]
        with self.assertRaisesRegex(self.identify.IdentifyError, "electrical run 'steps'.*ended on over_current"):
            self.procedure(yes=True).run()
        self.assertEqual(["commission"], self.ident_calls)

    def test_a_motion_beyond_its_bound_runs_again_smaller(self):
        self.fake.excite_results = ["done"] * 4 + ["excursion"]
        self.assertEqual(0, self.procedure(yes=True).run())
        floor = [e for e in self.fake.excitations if e[0] == "motion"]
        self.assertEqual([8.0, 4.8, 8.0, 3.0, 3.45], [e[2] for e in floor])

    def test_the_drive_moves_at_most_60_s_in_the_whole_procedure_even_with_every_retry(self):
        # The bound on robot motion: what the drive was asked to run, and the worst case
        # in which every floor motion goes beyond its excursion bound as often as retried.
        self.assertEqual(0, self.procedure().run())
        asked_s = sum(e[3] for e in self.fake.excitations) / 1000.0
        self.assertIn(f"{asked_s:.1f} s of motion", "\n".join(self.log))
        for tick_us in (1000.0, 50.0):
            settings = self.identify.Settings(base="b", out="o", tick_us=tick_us)
            runs = [run for _, run in self.identify.plan(settings)]
            motion_s = sum(r.duration_ms for r in runs) / 1000.0
            retried_s = settings.retries * sum(r.duration_ms for r in runs if r.waveform == "motion") / 1000.0
            self.assertGreater(motion_s, 10.0)  # the procedure, not an empty plan
            self.assertLessEqual(motion_s + retried_s, 60.0, f"tick {tick_us} us")
            if tick_us == 1000.0:
                self.assertAlmostEqual(asked_s, motion_s, places=6)

    def test_phases_are_split_to_fit_a_small_capture_buffer_at_one_period_each(self):
        runs = self.identify.plan(self.identify.Settings(base="b", out="o", tick_us=50, capture_samples=2048))
        for placement, run in runs:
            samples = run.duration_ms * 1000.0 / (50 * run.ticks_per_sample)
            self.assertLessEqual(samples, 2048, run)
        periods = {}
        for _, run in runs:
            periods.setdefault(run.phase, set()).add(run.ticks_per_sample)
        self.assertEqual({1}, periods["electrical"])  # the PWM rate: L is identified
        self.assertTrue(all(len(p) == 1 for p in periods.values()), periods)
        self.assertGreater(sum(r.phase == "electrical" for _, r in runs), 2)  # split into runs

    def test_electrical_only_commissions_then_fits_the_electrical_phase_alone(self):
        self.assertEqual(0, self.procedure(electrical_only=True).run())
        self.assertEqual(["pulses", "steps", "prbs"], [e[0] for e in self.fake.excitations])
        self.assertEqual(["commissioning", "electrical"], self.phases_in_capture())
        self.assertEqual(["identifiable", "commission", "fit"], self.ident_calls)  # no held-out floor motion
        self.assertIn("--electrical-only", self.ident_commands[2])
        self.assertEqual(2, len(self.prompts))  # floor for commissioning, then lifted
        text = "\n".join(self.log)
        self.assertIn("validation: not run", text)
        # kiwi-ident, not this module, says whether the default 1 ms tick gives L; its answer is relayed
        self.assertEqual(["kiwi-ident", "identifiable", "--electrical-period-us", "1000"], self.ident_commands[0])
        self.assertIn("identifiable: fine", text)
        self.assertIn("take the base file's inertias", text)
        self.assertTrue((self.work / "identified.csv").exists())

    def test_electrical_only_at_the_pwm_rate_records_every_tick(self):
        runs = self.identify.plan(self.identify.Settings(base="b", out="o", tick_us=50, electrical_only=True))
        self.assertEqual(["commissioning"] + ["electrical"] * (len(runs) - 1), [r.phase for _, r in runs])
        self.assertEqual({1}, {r.ticks_per_sample for _, r in runs if r.phase == "electrical"})
        # 1.8 s of electrical runs in a buffer of 1.09 s at 50 us
        self.assertEqual(1800, sum(r.duration_ms for _, r in runs if r.phase == "electrical"))

    def test_electrical_only_with_a_kiwi_ident_that_cannot_say_what_it_identifies_runs_nothing(self):
        self.answers["identifiable"] = (109, "The following argument was not expected: identifiable")
        with self.assertRaisesRegex(self.identify.IdentifyError, "identifiable failed.*rebuild.*nothing run"):
            self.procedure(electrical_only=True, yes=True).run()
        self.assertEqual([], self.fake.excitations)

    def test_electrical_from_a_file_records_no_electrical_run_and_fits_with_the_file(self):
        electrical = self.work / "electrical.csv"
        electrical.write_text("# identified,L_1,0.0002,1e-06,H,...\n")
        self.assertEqual(0, self.procedure(electrical_from=str(electrical), yes=True).run())
        self.assertEqual(["pulses", "steps", "motion", "motion", "motion", "motion"],
                         [e[0] for e in self.fake.excitations])
        self.assertEqual(["commissioning", "blocks", "floor", "validation"], self.phases_in_capture())
        self.assertEqual(["commission", "fit", "validate"], self.ident_calls)
        fit = self.ident_commands[1]
        self.assertEqual(str(electrical), fit[fit.index("--electrical-from") + 1])
        self.assertNotIn("--electrical-only", fit)
        self.assertIn("no electrical runs", "\n".join(self.log))

    def test_electrical_from_a_missing_file_runs_nothing(self):
        with self.assertRaisesRegex(self.identify.IdentifyError, "no such file.*--electrical-only.*nothing run"):
            self.procedure(electrical_from=str(self.work / "none.csv"), yes=True).run()
        self.assertEqual([], self.fake.excitations)

    def test_a_commissioned_robot_can_skip_the_wiring_check(self):
        self.assertEqual(0, self.procedure(electrical_only=True, skip_commissioning=True).run())
        self.assertEqual(["steps", "prbs"], [e[0] for e in self.fake.excitations])
        self.assertEqual(["electrical"], self.phases_in_capture())
        self.assertEqual(["identifiable", "fit"], self.ident_calls)
        self.assertEqual(1, len(self.prompts))  # lifted only
        self.assertIn("does not check the wiring", "\n".join(self.log))

    def test_a_drive_slower_than_real_time_gets_the_run_wait_it_is_given(self):
        from kiwidrive import cli
        argv = ["identify", "--base", "b.csv", "--out", str(self.work / "o.csv"), "--yes"]
        self.assertEqual(60.0, cli.parser().parse_args(argv).run_wait)
        args = cli.parser().parse_args(argv + ["--run-wait", "300"])
        with unittest.mock.patch.object(self.identify, "Procedure") as procedure:
            procedure.return_value.run.return_value = 0
            self.assertEqual(0, self.identify.main(args, None, self.drive))
        settings = procedure.call_args.args[1]
        self.assertEqual(300.0, settings.run_wait_s)

    def test_an_unreachable_drive_says_what_to_check(self):
        from kiwidrive import cli
        import contextlib
        import io
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = cli.main(["--can", self.channel, "--interface", "virtual", "--node-id", "7",
                             "--heartbeat-timeout", "0.3", "identify", "--base", "b.csv", "--out",
                             str(self.work / "o.csv"), "--yes"])
        self.assertEqual(3, code)
        self.assertIn("CAN cable", err.getvalue())
        self.assertIn("is the node id right?", err.getvalue())


class _Lines:
    """A stream that keeps each line written (the procedure's log)."""

    def __init__(self, lines):
        self.lines = lines

    def write(self, text):
        self.lines.extend(text.splitlines())

    def flush(self):
        pass


class Console(WithFake):
    """The web console's server (kiwidrive ui) through aiohttp's test client."""

    def test_slow_page_loses_its_oldest_batches_and_counts_them(self):
        from kiwidrive import console
        client = console.Client(ws=None, number=1)
        for n in range(console.CLIENT_QUEUE_BATCHES + 10):
            client.offer({"n": n})
        self.assertEqual(10, client.dropped_batches)
        self.assertEqual({"n": 10}, client.queue.get_nowait())

    def test_lock_commands_and_a_closed_page_stops_the_stream(self):
        import asyncio
        from aiohttp.test_utils import TestClient, TestServer
        from kiwidrive import console

        async def receive(ws, kind, accept=lambda message: True):
            while True:
                message = await asyncio.wait_for(ws.receive_json(), 20)
                if message["type"] == kind and accept(message):
                    return message

        async def request(ws, cmd, **args):
            await ws.send_json({"id": cmd, "cmd": cmd, "args": args})
            return await receive(ws, "reply", lambda m: m["cmd"] == cmd)

        async def scenario():
            server = console.Console(self.drive.network, self.drive)
            async with TestClient(TestServer(console.make_app(server))) as http:
                page = await http.get("/")
                self.assertIn("uPlot", await page.text())
                self.assertEqual(200, (await http.get("/vendor/uplot/uPlot.iife.min.js")).status)
                a, b = await http.ws_connect("/ws"), await http.ws_connect("/ws")
                hello = await receive(a, "hello")
                self.assertEqual([p["name"] for p in protocol.PARAMETERS], [p["name"] for p in hello["parameters"]])
                batch = await receive(a, "batch", lambda m: any(f[2] == "EstimatedTwist" for f in m["frames"]))
                sequences = [f[0] for f in batch["frames"]]
                self.assertEqual(list(range(sequences[0], sequences[0] + len(sequences))), sequences)

                refused = await request(b, "enable", mode="twist")
                self.assertFalse(refused["ok"])
                self.assertIn("take the control lock first", refused["error"])
                self.assertTrue((await request(a, "lock"))["ok"])
                other = await request(b, "lock")
                self.assertFalse(other["ok"])
                self.assertIn("holds the control lock", other["error"])

                self.assertTrue((await request(a, "enable", mode="twist"))["ok"])
                self.assertTrue((await request(a, "twist", xi_dot_m_s=0.2, eta_dot_m_s=0, omega_rad_s=0))["ok"])
                await receive(b, "batch", lambda m: m["status"]["commanded"] is not None
                              and m["status"]["commanded"]["values"]["xi_dot_m_s"] == 0.2)
                written = await request(a, "param_write", name="stall_time_ms", value=700)
                self.assertFalse(written["ok"])  # not while enabled: the drive's refusal reaches the page
                self.assertIn("not_while_enabled", written["error"])

                await a.close()
                stopped = await receive(b, "batch", lambda m: "command_timeout" in m["status"]["faults"])
                self.assertIsNone(stopped["status"]["commanded"])
                self.assertFalse(stopped["status"]["locked"])
                await b.close()
            server.close()

        asyncio.run(scenario())


class GainFile(unittest.TestCase):
    """Gain files that are not of this drive's layout are refused before anything is sent."""

    @staticmethod
    def write(directory, pi_at=239, count=273, period_s=0.001):
        # mimo.ts_s, then one row of filler values up to pi.ts_s, then the rest.
        path = Path(directory) / "g.txt"
        rest = count - pi_at - 1
        path.write_text(f"# kiwidrive gain set (kiwi-gains)\nmimo.ts_s {period_s}\n"
                        f"mimo.feedback {' '.join(['0.5'] * (pi_at - 1))}\npi.ts_s {period_s}\n"
                        f"pi.rest {' '.join(['-2.25'] * rest)}\n", encoding="utf-8")
        return path

    def test_a_file_of_another_layout_is_refused_before_anything_is_sent(self):
        from kiwidrive import gains
        with tempfile.TemporaryDirectory() as directory:
            with self.assertRaisesRegex(ValueError, "the drive takes 273"):
                gains.payload(gains.read_gain_file(self.write(directory, count=272)))
            with self.assertRaisesRegex(ValueError, "pi.ts_s at value 239"):
                gains.payload(gains.read_gain_file(self.write(directory, pi_at=238)))
            # The right count and periods, other fields.
            with self.assertRaisesRegex(ValueError, "not those of this drive's firmware: layout signature 0x"):
                gains.payload(gains.read_gain_file(self.write(directory)))

    def test_the_signature_is_fnv_1a_over_name_size_entries(self):
        from kiwidrive import gains
        # FNV-1a 32 of the bytes "a:1/": the published offset basis and prime, by hand.
        expected = 0x811C9DC5
        for byte in b"a:1/":
            expected = ((expected ^ byte) * 16777619) % 2**32
        self.assertEqual(gains.layout_signature([("a", 1)]), expected)
        self.assertNotEqual(gains.layout_signature([("a", 1), ("b", 9)]), gains.layout_signature([("b", 9), ("a", 1)]))
        self.assertNotEqual(gains.layout_signature([("a", 1)]), gains.layout_signature([("a", 2)]))

    def test_every_reason_the_drive_gives_has_a_hint(self):
        from kiwidrive import gains
        reasons = set(protocol.VALUE_TABLES["GainUploadReason"].values()) - {"none"}
        self.assertEqual(reasons - set(gains.HINTS), set())


class GainLayout(unittest.TestCase):
    """gains.py against the firmware's gain layout, as host_tests/firmware/gain_layout_vector prints it
    (ctest passes the program in KIWI_GAIN_LAYOUT_VECTOR)."""

    @classmethod
    def setUpClass(cls):
        program = os.environ.get("KIWI_GAIN_LAYOUT_VECTOR")
        if not program:
            raise unittest.SkipTest("KIWI_GAIN_LAYOUT_VECTOR is not set: run it with ctest -R kiwidrive.unit.GainLayout")
        lines = subprocess.run([program], capture_output=True, text=True, check=True).stdout.splitlines()
        cls.firmware_signature = int(lines[0].split()[1], 16)
        cls.layout = [(name, int(size)) for name, size in (line.split() for line in lines[1:])]

    def write(self, directory, layout, period_s=0.001):
        """A gain file of layout: every value distinct, both periods period_s."""
        path = Path(directory) / "g.txt"
        rows, value = [], 0.25
        for name, size in layout:
            values = []
            for _ in range(size):
                values.append(period_s if name.endswith(".ts_s") else value)
                value += 0.125
            rows.append(f"{name} {' '.join(repr(v) for v in values)}")
        path.write_text("# kiwidrive gain set (kiwi-gains)\n" + "\n".join(rows) + "\n", encoding="utf-8")
        return path

    def test_kiwidrive_computes_the_firmwares_signature(self):
        from kiwidrive import gains
        self.assertEqual(len(self.layout), 36)
        self.assertEqual(gains.layout_signature(self.layout), self.firmware_signature)
        self.assertEqual(gains.LAYOUT_SIGNATURE, self.firmware_signature)

    def test_payload_holds_format_count_period_signature_and_the_values_in_file_order(self):
        import struct
        from kiwidrive import gains
        with tempfile.TemporaryDirectory() as directory:
            data = gains.payload(gains.read_gain_file(self.write(directory, self.layout)))
        self.assertEqual(len(data), 12 + 4 * 273)
        self.assertEqual(struct.unpack_from("<HHII", data), (2, 273, 1000, self.firmware_signature))
        values = struct.unpack_from("<273f", data, 12)
        self.assertAlmostEqual(values[0], 0.001, places=9)
        self.assertEqual(values[1], 0.375)
        self.assertAlmostEqual(values[239], 0.001, places=9)
        self.assertEqual(values[272], 0.25 + 0.125 * 272)

    def test_a_file_with_two_fields_swapped_is_refused_before_anything_is_sent(self):
        from kiwidrive import gains
        names = [name for name, _ in self.layout]
        swapped = list(self.layout)
        first, second = names.index("mimo.angle_from_voltage"), names.index("mimo.wheel_speeds_from_twist")
        self.assertEqual(swapped[first][1], swapped[second][1])  # the same size: only the names tell
        swapped[first], swapped[second] = swapped[second], swapped[first]
        with tempfile.TemporaryDirectory() as directory:
            with self.assertRaisesRegex(ValueError, "design the set with the kiwi-gains of the same release"):
                gains.payload(gains.read_gain_file(self.write(directory, swapped)))


class GeneratedTable(unittest.TestCase):
    def test_committed_table_matches_protocol_json(self):
        result = subprocess.run([sys.executable, str(SOURCE / "firmware/protocol/generate_python.py"), "--check"],
                                capture_output=True, text=True)
        self.assertEqual(0, result.returncode, result.stdout + result.stderr)

    def test_check_fails_on_a_changed_protocol(self):
        changed = json.loads((SOURCE / "firmware/protocol/protocol.json").read_text())
        changed["messages"][2]["signals"][0]["factor"] = 0.002
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "protocol.json")
            Path(path).write_text(json.dumps(changed))
            result = subprocess.run([sys.executable, str(SOURCE / "firmware/protocol/generate_python.py"),
                                     "--check", "--protocol", path], capture_output=True, text=True)
        self.assertEqual(1, result.returncode)
        self.assertIn("regenerate with: firmware/protocol/generate_python.py", result.stdout)
        self.assertIn("0.002", result.stdout)


if __name__ == "__main__":
    unittest.main()
