"""A simulated kiwidrive on python-can's in-process virtual bus, for unit tests
of the host library without CAN hardware.

It encodes and decodes with the DBC file (through the DBC reader of
host_tests/hil/python_can_client.py) and takes the parameter table from
protocol.json, never from the library's generated table: the library and the
fake meet only on the wire, so a codec error on either side shows.
It follows the firmware's state machine (firmware/app/src/state_machine.cpp),
the alive-counter rule, the command timeout, parameter statuses, the
emergency stop and the refused enable onto an uploaded gain set it does not
hold (it holds none; a gain status request is answered); the estimated twist
follows the commanded one at once. An excitation (CaptureRequest excite, in
open_loop_voltage) ends at once with the next of `excite_results` (done when
none is left) and a capture of a few quiet samples; `excitations` lists them.
"""

import importlib.util
import json
import struct
import threading
import time
import zlib
from pathlib import Path

import can

SOURCE = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("dbc_client", SOURCE / "host_tests/hil/python_can_client.py")
dbc_client = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(dbc_client)
DBC = dbc_client.Dbc(SOURCE / "firmware/protocol/kiwidrive.dbc")
PROTOCOL = json.loads((SOURCE / "firmware/protocol/protocol.json").read_text())
DBC_NODE = PROTOCOL["node_id"]["dbc_node_id"]
STATES = {name: int(code) for code, name in PROTOCOL["value_tables"]["DriveState"].items()}
COMMANDS = {int(code): name for code, name in PROTOCOL["value_tables"]["StateCommandCode"].items()}
FAULTS = {entry["name"]: entry["bit"] for entry in PROTOCOL["fault_bits"]}
PARAMETER_INDEX = {entry["name"]: entry["index"] for entry in PROTOCOL["parameters"]}
COMMAND_TIMEOUT = PARAMETER_INDEX["command_timeout_ms"]
FIRST_COMMAND_TIMEOUT = PARAMETER_INDEX["first_command_timeout_ms"]
GAIN_SET = PARAMETER_INDEX["gain_set"]
UPLOADED_GAIN_SET = 3  # the gain_set value of the set uploaded over CAN
STATUS = {name: int(code) for code, name in PROTOCOL["value_tables"]["ParameterStatus"].items()}

# (state, command) -> next state; pairs not listed are refused, "same" leaves the state.
TRANSITIONS = {
    ("switch_on_disabled", "shutdown"): "ready_to_switch_on",
    ("switch_on_disabled", "disable_voltage"): "same", ("switch_on_disabled", "quick_stop"): "same",
    ("ready_to_switch_on", "shutdown"): "same", ("ready_to_switch_on", "switch_on"): "switched_on",
    ("ready_to_switch_on", "disable_voltage"): "switch_on_disabled",
    ("ready_to_switch_on", "quick_stop"): "switch_on_disabled",
    ("switched_on", "switch_on"): "same", ("switched_on", "disable_operation"): "same",
    ("switched_on", "enable_operation"): "operation_enabled", ("switched_on", "shutdown"): "ready_to_switch_on",
    ("switched_on", "disable_voltage"): "switch_on_disabled", ("switched_on", "quick_stop"): "switch_on_disabled",
    ("operation_enabled", "enable_operation"): "same", ("operation_enabled", "disable_operation"): "switched_on",
    ("operation_enabled", "shutdown"): "ready_to_switch_on",
    ("operation_enabled", "disable_voltage"): "switch_on_disabled",
    ("operation_enabled", "quick_stop"): "quick_stop_active",
    ("quick_stop_active", "quick_stop"): "same", ("quick_stop_active", "disable_voltage"): "switch_on_disabled",
}
MOTION = {"TwistCommand": 0, "WheelSpeedCommand": 1, "VoltageCommand": 2}
EXCITATION_WAVEFORMS = {int(code): name for code, name in PROTOCOL["value_tables"]["ExcitationWaveform"].items()}
EXCITATION_RESULTS = {"none": 0, "running": 1, "done": 2, "fault": 3, "over_current": 4, "excursion": 5,
                      "stopped_by_host": 6}


class FakeDrive:
    def __init__(self, channel, node_id=1, telemetry_period_s=0.01, heartbeat_period_s=0.02):
        self.node_id = node_id
        self.bus = can.Bus(interface="virtual", channel=channel, receive_own_messages=False)
        self.telemetry_period_s = telemetry_period_s
        self.heartbeat_period_s = heartbeat_period_s
        self.state = "switch_on_disabled"
        self.mode = 0
        self.fault_bits = 0
        self.persistent_fault = None  # a fault name whose cause does not go away
        self.ignore_state_commands = False
        self.late_gain_answer = False  # answer each gain status request after a stale answer
        self.params = {p["index"]: float(p["default"]) for p in PROTOCOL["parameters"]}
        self.flash = dict(self.params)
        self.twist = (0.0, 0.0, 0.0)
        self.last_alive = None
        self.last_motion_s = 0.0
        self.motion_seen = False  # a motion frame since enable_operation
        self.quick_stop_until = 0.0
        self.received = []  # (message name, values) of every frame for this node
        # The capture buffer: samples of nine int16 (voltage mV, current mA, increments),
        # CaptureData frames to lose (by index, once each) and a CRC to report instead.
        self.capture_samples = []
        self.capture_id = 0
        self.lose_frames = set()
        self.reported_crc = None
        self.excitation_result = 0  # the header's: none until an excitation
        self.excite_results = []  # results (by name) the next excitations end with
        self.excitations = []  # (waveform, target, amplitude_v, duration_ms, ticks_per_sample) of each run
        self.lock = threading.Lock()
        self.running = True
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def close(self):
        self.running = False
        self.thread.join(2)
        self.bus.shutdown()

    # --- wire
    def send(self, name, **values):
        message = DBC.messages[name]
        self.bus.send(can.Message(arbitration_id=message.frame_id - DBC_NODE + self.node_id,
                                  data=message.encode(values), is_extended_id=False))

    # The fake's clock: wall time, except that one pass of its loop counts at
    # most this long. A test process descheduled on a loaded machine stops the
    # fake as it stops the library under test (a lock-step drive does the same),
    # so the fake's timeouts count only time in which the host could have sent.
    MAX_PASS_S = 0.01

    def _run(self):
        now = 0.0
        next_heartbeat = next_telemetry = now
        alive = 0
        last_wall = time.monotonic()
        while self.running:
            frame = self.bus.recv(timeout=0.002)
            wall = time.monotonic()
            now += min(wall - last_wall, self.MAX_PASS_S)
            last_wall = wall
            if frame is not None:
                self._handle(frame, now)
            with self.lock:
                self._tick(now)
                if now >= next_heartbeat:
                    alive = (alive + 1) & 0xFF
                    self.send("Heartbeat", state=STATES[self.state], mode=self.mode, fault_bits=self.fault_bits,
                              alive_counter=alive)
                    next_heartbeat = now + self.heartbeat_period_s
                if now >= next_telemetry:
                    xi, eta, omega = self.twist
                    self.send("EstimatedTwist", xi_dot_m_s=xi, eta_dot_m_s=eta, omega_rad_s=omega)
                    self.send("WheelSpeeds", wheel_speed_1_rad_s=10 * xi, wheel_speed_2_rad_s=10 * eta,
                              wheel_speed_3_rad_s=omega)
                    self.send("DiagnosticsInput", out_of_range_count=3)
                    next_telemetry = now + self.telemetry_period_s

    def _tick(self, now):
        # As the drive: the longer first-command window until the first motion frame.
        timeout_ms = self.params[COMMAND_TIMEOUT] if self.motion_seen else self.params[FIRST_COMMAND_TIMEOUT]
        if self.state == "operation_enabled" and now - self.last_motion_s > timeout_ms / 1000.0:
            self._fault("command_timeout")
        if self.state == "quick_stop_active" and now >= self.quick_stop_until:
            self.state = "switch_on_disabled"
            self.twist = (0.0, 0.0, 0.0)
        if self.state == "fault_reaction_active":
            self.state = "fault"

    def _fault(self, name):
        self.fault_bits |= 1 << FAULTS[name]
        self.twist = (0.0, 0.0, 0.0)
        if self.state != "fault":
            self.state = "fault_reaction_active"

    def _handle(self, frame, now):
        node = frame.arbitration_id & 0xF
        message = DBC.by_id.get(frame.arbitration_id - node + DBC_NODE)
        if message is None or node != self.node_id or len(frame.data) != message.dlc:
            return
        values = message.decode(frame.data)
        with self.lock:
            self.received.append((message.name, values))
            if message.name == "StateCommand":
                self._state_command(COMMANDS[int(values["command"])], int(values["mode"]), now)
            elif message.name in MOTION:
                self._motion(message.name, values, now)
            elif message.name == "EmergencyStop" and int(values["confirm"]) == 0x5AFE:
                self._fault("emergency_stop")
            elif message.name == "ParameterRequest":
                self._parameter(int(values["operation"]), int(values["index"]), values["value"])
            elif message.name == "CaptureRequest":
                self._capture_request(values)
            elif message.name == "GainUploadRequest" and int(values["operation"]) == 0:  # status
                request_id = int(values["request_id"])
                if self.late_gain_answer:  # first a late answer to the request before this one
                    self.send("GainUploadStatus", state=1, reason=0, slot=UPLOADED_GAIN_SET, next_frame=7,
                              refused_count=0, stored=0, request_id=(request_id - 1) % 16)
                self.send("GainUploadStatus", state=0, reason=0, slot=UPLOADED_GAIN_SET, next_frame=0,
                          refused_count=0, stored=0, request_id=request_id)

    def _state_command(self, command, mode, now):
        if self.ignore_state_commands:
            return
        if self.state == "fault":
            if command == "fault_reset":
                self.fault_bits = 0
                self.state = "switch_on_disabled"
                if self.persistent_fault:
                    self._fault(self.persistent_fault)
            return
        target = TRANSITIONS.get((self.state, command))
        if target is None or target == "same":
            return
        if target == "operation_enabled" and self.state == "switched_on" and \
                self.params[GAIN_SET] == UPLOADED_GAIN_SET:
            return  # no uploaded set to run
        if target == "operation_enabled":
            self.mode = mode
            self.last_motion_s = now
            self.motion_seen = False
            self.last_alive = None
        if target == "quick_stop_active":
            self.quick_stop_until = now + 0.1
        if target != "operation_enabled":
            self.twist = (0.0, 0.0, 0.0)
        self.state = target

    def _motion(self, name, values, now):
        if self.state != "operation_enabled" or MOTION[name] != self.mode:
            return
        alive = int(values["alive_counter"])
        if self.last_alive is not None and not 1 <= (alive - self.last_alive) % 256 <= 8:
            if 8 < (alive - self.last_alive) % 256 < 128:
                self.last_alive = alive  # a jump: the next frame in sequence is followed
            return
        self.last_alive = alive
        self.last_motion_s = now
        self.motion_seen = True
        if name == "TwistCommand":
            self.twist = (values["xi_dot_m_s"], values["eta_dot_m_s"], values["omega_rad_s"])

    def record(self, samples):
        """A new complete capture of these samples (tuples of nine ints)."""
        with self.lock:
            self.capture_samples = list(samples)
            self.capture_id = self.capture_id % 255 + 1

    def _capture_bytes(self):
        return b"".join(struct.pack("<9h", *sample) for sample in self.capture_samples)

    def _send_frame(self, index, chunk):
        self.send("CaptureData", frame_index=index, **{f"byte_{i}": chunk[i] for i in range(6)})

    def _capture_request(self, values):
        data = self._capture_bytes()
        crc = zlib.crc32(data) if self.reported_crc is None else self.reported_crc
        header = struct.pack("<6BHI", 2 if self.capture_id else 0, 1 if self.capture_id else 0,
                             self.excitation_result, self.capture_id, 1, 0, len(self.capture_samples), crc)
        operation = int(values["operation"])
        if operation == 2:
            self._excite(values)
            return
        if operation == 0:
            self._send_frame(0, header[:6])
            self._send_frame(1, header[6:])
            return
        first = int(values["first_frame"])
        if operation != 1 or int(values["capture_id"]) != self.capture_id or first >= 2 + len(data) // 6:
            return  # counted and ignored, as the firmware does
        for index in range(max(first, 2), min(max(first, 2) + 64, 2 + len(data) // 6)):
            if index in self.lose_frames:
                self.lose_frames.discard(index)
                continue
            self._send_frame(index, data[(index - 2) * 6:(index - 1) * 6])

    def _excite(self, values):
        if self.state != "operation_enabled" or self.mode != MOTION["VoltageCommand"]:
            return  # refused and counted, as the firmware does
        self.excitations.append((EXCITATION_WAVEFORMS[int(values["waveform"])], int(values["target"]),
                                 round(values["amplitude_v"], 2), values["duration_ms"],
                                 int(values["ticks_per_sample"])))
        result = self.excite_results.pop(0) if self.excite_results else "done"
        self.capture_samples = [(0,) * 9] * 30
        self.capture_id = self.capture_id % 255 + 1
        self.excitation_result = EXCITATION_RESULTS[result]
        if result == "fault":
            self._fault("over_current")

    def _parameter(self, operation, index, value):
        status = "ok"
        enabled = self.state in ("operation_enabled", "quick_stop_active", "fault_reaction_active")
        if operation != 0 and enabled:
            status = "not_while_enabled"
        elif operation == 0:
            status = "ok" if index in self.params else "unknown_index"
        elif operation == 1:
            entry = next((p for p in PROTOCOL["parameters"] if p["index"] == index), None)
            if entry is None:
                status = "unknown_index"
            elif not entry["min"] <= value <= entry["max"]:
                status = "out_of_range"
            else:
                self.params[index] = round(value) if entry.get("integer") else value
        elif operation == 2:
            self.flash = dict(self.params)
        elif operation == 3:
            self.params = {p["index"]: float(p["default"]) for p in PROTOCOL["parameters"]}
        self.send("ParameterResponse", operation=operation, index=index, status=STATUS[status],
                  value=self.params.get(index, 0.0))
        if status == "ok" and operation == 1 and index == 0:
            self.node_id = int(self.params[0])
