"""Drive and Network: talk to kiwidrives over python-can.

One Network owns one python-can bus and one reader thread (can.Notifier); any
number of Drive objects (one per node id) share it. A Drive keeps the latest
decoded frame of each kind (its telemetry), follows the Heartbeat's state,
walks the state machine, streams motion commands in the background and
reads and writes parameters.
"""

import collections
import json
import socket
import threading
import time

import can

from . import protocol
from .capture import CaptureReader
from .gains import SLOT as GAIN_SLOT, GainUploader
from .errors import BusError, KiwidriveError, NoHeartbeat, NoResponse, ParameterRefused, TransitionRefused
from .protocol import MESSAGES, ProtocolError

# The firmware accepts the documented enable sequence only when the first
# motion frame follows enable_operation at once (a cyclic master's habit); so
# the stream starts right after enable_operation is sent instead of after the
# heartbeat reports operation_enabled. Set to False once the drive accepts the
# documented sequence; nothing else depends on it.
STREAM_MOTION_WITH_ENABLE_OPERATION = True

MOTION_MESSAGES = {
    "twist": ("TwistCommand", ("xi_dot_m_s", "eta_dot_m_s", "omega_rad_s")),
    "wheel_speed": ("WheelSpeedCommand", ("wheel_speed_1_rad_s", "wheel_speed_2_rad_s", "wheel_speed_3_rad_s")),
    "open_loop_voltage": ("VoltageCommand", ("voltage_1_v", "voltage_2_v", "voltage_3_v")),
}
EMERGENCY_STOP_CONFIRM = MESSAGES["EmergencyStop"].signals[0].raw_min  # the only value in range


class Frame(collections.namedtuple("Frame", "timestamp node_id name values arrival", defaults=(0,))):
    """One decoded frame: bus timestamp (s), node id, message name, physical values by signal name,
    and its arrival number on this host (1, 2, ...; 0 for a frame this host sent). The timestamp is
    the interface's clock, which need not be time.time(): order answers by arrival."""


def default_interface(channel):
    """slcan for serial adapters (a /dev path or COM port), SocketCAN otherwise."""
    return "slcan" if channel.startswith("/dev/") or channel.upper().startswith("COM") else "socketcan"


def _enlarge_receive_buffer(bus, size_bytes=8 << 20):
    """A SocketCAN socket buffers a few hundred frames by default: a host process
    that loses the CPU for a second on a loaded machine would drop frames.
    (SO_RCVBUFFORCE needs CAP_NET_ADMIN; SO_RCVBUF is capped by net.core.rmem_max.)"""
    sock = getattr(bus, "socket", None)
    if sock is None or not hasattr(sock, "setsockopt"):
        return
    for option in (getattr(socket, "SO_RCVBUFFORCE", None), socket.SO_RCVBUF):
        if option is None:
            continue
        try:
            sock.setsockopt(socket.SOL_SOCKET, option, size_bytes)
            return
        except OSError:
            continue


class Network:
    """One CAN bus shared by several drives.

    Network(channel="vcan0") opens SocketCAN; a serial path such as
    "/dev/ttyACM0" or "/dev/pts/3" opens an slcan adapter (tty_baudrate sets
    the serial rate). bus= takes an already opened python-can bus instead (the
    caller keeps ownership).
    """

    def __init__(self, channel="vcan0", interface=None, bus=None, tty_baudrate=3000000, bitrate=None,
                 hil_frames=False, **bus_options):
        self.channel = channel
        self._own_bus = bus is None
        if bus is None:
            interface = interface or default_interface(channel)
            options = dict(bus_options)
            if not hil_frames:
                # The lock-step HIL exchange (3 frames per millisecond) is for the plant; the
                # kernel (or python-can) drops it before it costs this process any time.
                options.setdefault("can_filters", [
                    {"can_id": m.base, "can_mask": protocol.BASE_ID_MASK, "extended": False} for m in MESSAGES.values()
                    if m.sender != "Plant" and m.name != "HilActuator"])
            if interface == "slcan":
                options.setdefault("ttyBaudrate", tty_baudrate)
                options.setdefault("bitrate", bitrate or protocol.BITRATE_BIT_S)
            elif bitrate is not None:
                options["bitrate"] = bitrate
            try:
                bus = can.Bus(interface=interface, channel=channel, **options)
            except (OSError, can.CanError, ValueError) as error:
                if interface == "socketcan" and getattr(error, "errno", None) == 97:
                    hint = "this kernel has no SocketCAN (modprobe can_raw; on this project's machines run under scripts/with-vcan)"
                elif interface == "socketcan":
                    hint = f"is `{channel}` up (ip link show {channel})?"
                else:
                    hint = f"is the adapter plugged in and `{channel}` readable?"
                raise BusError(f"cannot open {interface} channel {channel}: {error}; {hint}") from error
        self.interface = interface or "custom"
        self.bus = bus
        _enlarge_receive_buffer(bus)
        self._send_lock = threading.Lock()
        self._lock = threading.RLock()  # drive() holds it while Drive.__init__ attaches
        self._drives = {}
        self._listeners = []
        self._bits_window = collections.deque()
        self.frames_received = 0
        self.frames_undecodable = 0
        self.heartbeat_nodes = set()
        self._notifier = can.Notifier(bus, [self._on_message], timeout=0.1)

    # --- lifetime
    def close(self):
        self._notifier.stop()
        for drive in list(self._drives.values()):
            drive._stop_stream()
        if self._own_bus:
            self.bus.shutdown()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def drive(self, node_id=protocol.DEFAULT_NODE_ID, **options):
        """The Drive with this node id on this bus (created once)."""
        with self._lock:
            if node_id not in self._drives:
                self._drives[node_id] = Drive(network=self, node_id=node_id, **options)
            return self._drives[node_id]

    def _attach(self, drive):
        with self._lock:
            self._drives[drive.node_id] = drive

    def _detach(self, drive):
        with self._lock:
            if self._drives.get(drive.node_id) is drive:
                del self._drives[drive.node_id]

    # --- raw traffic
    def add_listener(self, callback):
        """callback(can.Message, Frame or None) for every frame on the bus, in the reader thread.
        Returns a function that removes it."""
        with self._lock:
            self._listeners.append(callback)

        def remove():
            with self._lock:
                if callback in self._listeners:
                    self._listeners.remove(callback)
        return remove

    def send(self, message_name, node_id, **values):
        message = MESSAGES[message_name]
        frame = can.Message(arbitration_id=message.frame_id(node_id), data=message.encode(**values),
                            is_extended_id=False)
        try:
            with self._send_lock:
                frame.timestamp = time.time()
                self.bus.send(frame, timeout=0.2)
        except can.CanError as error:
            raise BusError(f"{self.channel}: sending {message_name} to node {node_id} failed: {error}; "
                           f"is the bus up and is anything acknowledging frames?") from error
        # Listeners (recorders) see what this host sent as well as what it received.
        with self._lock:
            listeners = list(self._listeners)
        decoded = Frame(frame.timestamp, node_id, message_name, message.decode(frame.data))
        for listener in listeners:
            listener(frame, decoded)

    def bus_load(self, window_s=1.0):
        """Share of the nominal bitrate used by the frames received in the last window_s (worst-case stuffing)."""
        now = time.monotonic()
        with self._lock:
            while self._bits_window and self._bits_window[0][0] < now - window_s:
                self._bits_window.popleft()
            bits = sum(b for _, b in self._bits_window)
        return bits / (window_s * protocol.BITRATE_BIT_S)

    def _on_message(self, msg):
        if msg.is_error_frame or msg.is_remote_frame:
            return
        self.frames_received += 1
        message, node_id = protocol.identify(msg.arbitration_id) if not msg.is_extended_id else (None, None)
        frame = None
        if message is not None:
            try:
                frame = Frame(msg.timestamp, node_id, message.name, message.decode(msg.data), self.frames_received)
            except ProtocolError:
                self.frames_undecodable += 1
        with self._lock:
            self._bits_window.append((time.monotonic(), protocol.frame_bits(msg.dlc)))
            if len(self._bits_window) > 200000:
                self._bits_window.popleft()
            listeners = list(self._listeners)
            drive = self._drives.get(node_id) if frame is not None else None
        if frame is not None and frame.name == "Heartbeat":
            self.heartbeat_nodes.add(node_id)
        if drive is not None:
            drive._on_frame(frame)
        for listener in listeners:
            listener(msg, frame)


class Telemetry:
    """A snapshot of the latest frame of each kind one drive sent.

    frames maps message name to Frame; the properties give the usual values
    (None until that frame arrived)."""

    def __init__(self, frames, taken_at):
        self.frames = frames
        self.taken_at = taken_at

    def _values(self, name, signals):
        frame = self.frames.get(name)
        return None if frame is None else tuple(frame.values[s] for s in signals)

    def timestamp(self, name):
        frame = self.frames.get(name)
        return None if frame is None else frame.timestamp

    @property
    def state(self):
        frame = self.frames.get("Heartbeat")
        return None if frame is None else protocol.state_name(frame.values["state"])

    @property
    def mode(self):
        frame = self.frames.get("Heartbeat")
        return None if frame is None else protocol.VALUE_TABLES["DriveMode"].get(frame.values["mode"])

    @property
    def fault_bits(self):
        frame = self.frames.get("Heartbeat")
        return None if frame is None else frame.values["fault_bits"]

    @property
    def faults(self):
        bits = self.fault_bits
        return [] if bits is None else protocol.fault_names(bits)

    @property
    def wheel_speeds_rad_s(self):
        return self._values("WheelSpeeds", [f"wheel_speed_{i}_rad_s" for i in (1, 2, 3)])

    @property
    def motor_currents_a(self):
        return self._values("MotorCurrents", [f"motor_current_{i}_a" for i in (1, 2, 3)])

    @property
    def motor_voltages_v(self):
        return self._values("MotorVoltages", [f"motor_voltage_{i}_v" for i in (1, 2, 3)])

    @property
    def twist(self):
        """Estimated body twist (xi_dot m/s, eta_dot m/s, omega rad/s)."""
        return self._values("EstimatedTwist", ["xi_dot_m_s", "eta_dot_m_s", "omega_rad_s"])

    @property
    def pose(self):
        """Odometry pose (x m, y m, heading rad)."""
        return self._values("OdometryPose", ["x_m", "y_m", "heading_rad"])

    @property
    def bus_timing(self):
        frame = self.frames.get("BusTiming")
        return None if frame is None else dict(frame.values)

    @property
    def counters(self):
        """All bad-input and bus counters of the three diagnostics frames, merged."""
        merged = {}
        for name in ("DiagnosticsInput", "DiagnosticsProtocol", "DiagnosticsBus"):
            frame = self.frames.get(name)
            if frame is not None:
                merged.update(frame.values)
        return merged


class Drive:
    """One kiwidrive on a CAN bus.

        with Drive(channel="vcan0", node_id=1) as drive:
            drive.enable("twist")
            drive.twist(0.3, 0.0, 0.5)

    Without network= the Drive opens (and on close shuts) its own Network on
    channel; with network= several drives share one bus.
    """

    def __init__(self, channel="vcan0", node_id=protocol.DEFAULT_NODE_ID, network=None, interface=None,
                 command_period_s=0.02, state_timeout_s=3.0, heartbeat_timeout_s=2.0,
                 parameter_timeout_s=1.0, **bus_options):
        protocol.MESSAGES["Heartbeat"].frame_id(node_id)  # validates the node id
        self.node_id = node_id
        self.command_period_s = command_period_s
        self.state_timeout_s = state_timeout_s
        self.heartbeat_timeout_s = heartbeat_timeout_s
        self.parameter_timeout_s = parameter_timeout_s
        self._own_network = network is None
        self._condition = threading.Condition()
        self._latest = {}
        self._heartbeat_count = 0
        self._parameter_responses = collections.deque(maxlen=64)
        self._subscribers = []
        self._motion = None  # (message name, values) streamed while set
        self._alive_counter = 0
        self._stream_wakeup = threading.Event()
        self._stream_thread = None
        self._closed = False
        self.params = Parameters(self)
        self.capture = CaptureReader(self)
        self.gains = GainUploader(self)
        self.network = network or Network(channel, interface=interface, **bus_options)
        self.network._attach(self)

    # --- lifetime
    def close(self):
        if self._closed:
            return
        self._closed = True
        self._stop_stream()
        self.network._detach(self)
        if self._own_network:
            self.network.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        return f"Drive(channel={self.network.channel!r}, node_id={self.node_id})"

    # --- incoming
    def _on_frame(self, frame):
        with self._condition:
            self._latest[frame.name] = frame
            if frame.name == "Heartbeat":
                self._heartbeat_count += 1
            elif frame.name == "ParameterResponse":
                self._parameter_responses.append(frame)
            subscribers = list(self._subscribers)
            self._condition.notify_all()
        for callback in subscribers:
            callback(frame)

    @property
    def telemetry(self):
        """Telemetry snapshot: the latest frame of each kind, with bus timestamps."""
        with self._condition:
            return Telemetry(dict(self._latest), time.time())

    @property
    def state(self):
        return self.telemetry.state

    @property
    def faults(self):
        """Latched faults by name (from the latest heartbeat)."""
        return self.telemetry.faults

    def on_frame(self, callback):
        """callback(Frame) for every decoded frame of this drive (reader thread; keep it short).
        Returns a function that removes it."""
        with self._condition:
            self._subscribers.append(callback)

        def remove():
            with self._condition:
                if callback in self._subscribers:
                    self._subscribers.remove(callback)
        return remove

    def exchange(self, send, take, timeout_s):
        """Calls send() with a listener in place (the answer may come at once) and waits until
        take(frame) returns something other than None for a frame of this drive; that value, or
        None after timeout_s. take runs on the reader thread and sees only frames received after
        send() began: frames of an earlier exchange still on their way through the reader are no
        answer."""
        answer = []
        arrived = threading.Condition()
        arrived_before_send = [float("inf")]

        def on_frame(frame):
            if frame.arrival <= arrived_before_send[0]:
                return
            value = take(frame)
            if value is not None:
                with arrived:
                    answer.append(value)
                    arrived.notify_all()
        remove = self.on_frame(on_frame)
        try:
            arrived_before_send[0] = self.network.frames_received
            send()
            with arrived:
                arrived.wait_for(lambda: answer, timeout_s)
                return answer[0] if answer else None
        finally:
            remove()

    def frames(self, timeout_s=None, names=None):
        """Iterator over this drive's decoded frames as they arrive; stops after timeout_s without one."""
        queue = collections.deque()
        arrived = threading.Condition()

        def push(frame):
            if names is None or frame.name in names:
                with arrived:
                    queue.append(frame)
                    arrived.notify()
        remove = self.on_frame(push)
        try:
            while True:
                with arrived:
                    if not queue and not arrived.wait_for(lambda: queue, timeout_s):
                        return
                    frame = queue.popleft()
                yield frame
        finally:
            remove()

    def _context(self):
        t = self.telemetry
        return t.state, t.faults

    def _describe(self):
        state, faults = self._context()
        return f"state {state}, faults {', '.join(faults) if faults else 'none'}"

    def wait_heartbeat(self, timeout_s=None):
        """The latest Heartbeat frame; NoHeartbeat when none arrives within timeout_s."""
        timeout_s = self.heartbeat_timeout_s if timeout_s is None else timeout_s
        with self._condition:
            if self._condition.wait_for(lambda: "Heartbeat" in self._latest, timeout_s):
                return self._latest["Heartbeat"]
        others = sorted(self.network.heartbeat_nodes - {self.node_id})
        heard = f" (heartbeats from node id {', '.join(map(str, others))} were seen)" if others else ""
        raise NoHeartbeat(
            f"no heartbeat from node {self.node_id} on {self.network.channel} within {timeout_s:g} s{heard}: "
            f"is it powered? is the node id right? is `{self.network.channel}` up? "
            "Then the CAN cable, its 120 Ohm termination at both ends, and the bitrate (1 Mbit/s by default)")

    def wait_for_state(self, wanted, timeout_s=None, after=None):
        """Waits for a heartbeat (newer than heartbeat count `after`) reporting state `wanted`; True when seen."""
        timeout_s = self.state_timeout_s if timeout_s is None else timeout_s
        wanted_code = protocol.state_code(wanted)
        after = self._heartbeat_count if after is None else after

        def reached():
            beat = self._latest.get("Heartbeat")
            return self._heartbeat_count > after and beat is not None and beat.values["state"] == wanted_code
        with self._condition:
            return self._condition.wait_for(reached, timeout_s)

    def wait_at_rest(self, rest_rad_s, timeout_s):
        """Waits until the WheelSpeeds telemetry shows every wheel slower than rest_rad_s; True when seen."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            speeds = self.telemetry.wheel_speeds_rad_s
            if speeds is not None and max(abs(v) for v in speeds) < rest_rad_s:
                return True
            time.sleep(0.05)
        return False

    # --- state machine
    def _command(self, command, wanted, mode="twist"):
        before = self.state
        deadline = time.monotonic() + self.state_timeout_s
        reached = False
        send_error = None
        while not reached and time.monotonic() < deadline:
            with self._condition:
                mark = self._heartbeat_count
            try:
                self.network.send("StateCommand", self.node_id, command=command, mode=mode)
            except BusError as error:
                # A full transmit queue (a stalled bus or serial bridge): as a lost frame.
                send_error = error
                time.sleep(min(0.1, max(0.0, deadline - time.monotonic())))
                continue
            send_error = None
            if command == "enable_operation" and STREAM_MOTION_WITH_ENABLE_OPERATION:
                self._start_stream(mode)
            # A frame lost on a busy bus or in a starved receiver: each command is
            # idempotent in its target state, so it is repeated while nothing changed.
            reached = self.wait_for_state(wanted, timeout_s=min(1.0, max(0.0, deadline - time.monotonic())),
                                          after=mark)
            if self.state != before:
                break
        if not reached and not self.wait_for_state(wanted, timeout_s=max(0.0, deadline - time.monotonic()),
                                                   after=mark):
            if send_error is not None:
                raise send_error
            state, faults = self._context()
            raise TransitionRefused(
                f"node {self.node_id}: {command} did not reach {wanted} within {self.state_timeout_s:g} s; "
                f"the drive is in {state}, faults {', '.join(faults) if faults else 'none'}"
                + ("; send fault_reset (and remove the fault's cause) first" if state in ("fault", "fault_reaction_active") else ""),
                state, faults)

    def enable(self, mode="twist"):
        """shutdown, switch_on, enable_operation in `mode` (twist, wheel_speed or
        open_loop_voltage); then a zero command of that mode streams until told otherwise."""
        protocol.mode_code(mode)
        self.wait_heartbeat()
        state, faults = self._context()
        if state in ("fault", "fault_reaction_active"):
            raise TransitionRefused(
                f"node {self.node_id}: cannot enable in {state} (faults {', '.join(faults) or 'none'}): "
                f"call fault_reset() first", state, faults)
        if state == "operation_enabled" and self.telemetry.mode == mode:
            self._start_stream(mode)
            return
        if state == "operation_enabled":
            self.disable()
        try:
            self._command("shutdown", "ready_to_switch_on")
            self._command("switch_on", "switched_on")
            self._command("enable_operation", "operation_enabled", mode)
        except TransitionRefused as refused:
            self._stop_stream()
            raise self._why_enable_refused(refused) from refused
        except KiwidriveError:
            self._stop_stream()
            raise
        self._start_stream(mode)

    def _why_enable_refused(self, refused):
        """An enable_operation refused in switched_on: the drive needs the gain set that the gain_set
        parameter selects and no flash write pending. Names which is missing, else the refusal as it was."""
        if refused.state != "switched_on":
            return refused
        try:
            status = self.gains.status()
            gain_set = self.params.read("gain_set")
        except KiwidriveError:
            return refused
        if status["state"] == "storing":
            why = "the drive is writing its flash: enable again in a moment"
        elif gain_set == GAIN_SLOT and not status["stored"]:
            why = (f"gain_set is {GAIN_SLOT}, the uploaded set, and the drive holds none it can run (none was "
                   "uploaded, or the stored one does not fit this firmware): upload one with "
                   "`kiwidrive gains upload FILE`, or write gain_set 0 for the compiled-in set")
        else:
            return refused
        return TransitionRefused(f"node {self.node_id}: enable_operation refused: {why}", refused.state,
                                 refused.faults)

    def disable(self):
        """Bridges off (the robot coasts): disable_operation then shutdown; ends in ready_to_switch_on."""
        self._stop_stream()
        self.wait_heartbeat()
        state = self.state
        if state == "operation_enabled":
            self._command("disable_operation", "switched_on")
        if self.state in ("switched_on", "switch_on_disabled", "ready_to_switch_on"):
            self._command("shutdown", "ready_to_switch_on")
        else:
            state, faults = self._context()
            raise TransitionRefused(f"node {self.node_id}: cannot disable in {state}", state, faults)

    def quick_stop(self, wait=True):
        """Ramp down at the quick-stop deceleration; the drive ends in switch_on_disabled."""
        self._stop_stream()
        with self._condition:
            mark = self._heartbeat_count
        self.network.send("StateCommand", self.node_id, command="quick_stop", mode="twist")
        if wait and not self.wait_for_state("switch_on_disabled", after=mark):
            state, faults = self._context()
            raise TransitionRefused(f"node {self.node_id}: quick_stop did not end in switch_on_disabled; "
                                    f"the drive is in {state}", state, faults)

    def emergency_stop(self, source=0, wait=False):
        """EmergencyStop frame: works in every state, latches the emergency_stop fault."""
        self._stop_stream()
        self.network.send("EmergencyStop", self.node_id, confirm=EMERGENCY_STOP_CONFIRM, source=source)
        if wait and not self.wait_for_state("fault"):
            state, faults = self._context()
            raise TransitionRefused(f"node {self.node_id}: no fault after emergency_stop; the drive is in {state}",
                                    state, faults)

    def fault_reset(self):
        """Clears latched faults; ends in switch_on_disabled, or raises when a fault persists."""
        self._stop_stream()
        self.wait_heartbeat()
        if self.state != "fault":
            return
        self._command("fault_reset", "switch_on_disabled")

    # --- motion stream
    def _start_stream(self, mode):
        message, signals = MOTION_MESSAGES[mode]
        with self._condition:
            if self._motion is None or self._motion[0] != message:
                self._motion = (message, {s: 0.0 for s in signals})
        if self._stream_thread is None or not self._stream_thread.is_alive():
            self._stream_wakeup.clear()
            self._stream_thread = threading.Thread(target=self._stream, name=f"kiwidrive-{self.node_id}-stream",
                                                   daemon=True)
            self._stream_thread.start()
        self._stream_wakeup.set()

    def _stop_stream(self):
        with self._condition:
            self._motion = None
        self._stream_wakeup.set()
        thread = self._stream_thread
        if thread is not None and thread is not threading.current_thread():
            thread.join(1.0)
        self._stream_thread = None

    def _stream(self):
        while True:
            with self._condition:
                motion = self._motion
            if motion is None or self._closed:
                return
            self._alive_counter = (self._alive_counter + 1) & 0xFF
            try:
                self.network.send(motion[0], self.node_id, alive_counter=self._alive_counter, **motion[1])
            except BusError:
                pass  # the bus may come back; the drive's command timeout covers a lasting loss
            self._stream_wakeup.wait(self.command_period_s)
            self._stream_wakeup.clear()

    def _set_motion(self, mode, values):
        message, signals = MOTION_MESSAGES[mode]
        encoded = dict(zip(signals, values))
        MESSAGES[message].encode(alive_counter=0, **encoded)  # range check before it reaches the stream
        with self._condition:
            streaming = self._motion is not None and self._motion[0] == message
            if streaming:
                self._motion = (message, encoded)
        if not streaming:
            state, faults = self._context()
            raise TransitionRefused(f"node {self.node_id}: {mode} commands need enable({mode!r}) first; "
                                    f"the drive is in {state}", state, faults)
        self._stream_wakeup.set()  # the new command goes out now, not at the next period

    def twist(self, xi_dot_m_s, eta_dot_m_s, omega_rad_s):
        """Commands a body twist; it is re-sent every command_period_s until changed or disabled."""
        self._set_motion("twist", (xi_dot_m_s, eta_dot_m_s, omega_rad_s))

    def wheel_speeds(self, w1_rad_s, w2_rad_s, w3_rad_s):
        self._set_motion("wheel_speed", (w1_rad_s, w2_rad_s, w3_rad_s))

    def voltages(self, u1_v, u2_v, u3_v):
        self._set_motion("open_loop_voltage", (u1_v, u2_v, u3_v))

    def stop_commanding(self):
        """Stops the motion stream without a state command: the drive's command
        timeout then brings it to a stop (what a host that goes away does)."""
        self._stop_stream()

    @property
    def commanded(self):
        """(message name, values) being streamed, or None."""
        with self._condition:
            return None if self._motion is None else (self._motion[0], dict(self._motion[1]))

    def record(self, csv_path=None, candump_path=None):
        """Starts recording this drive's frames to CSV and the whole bus to a candump log;
        returns the Recorder (close it, or use it as a context manager, to stop)."""
        from .recorder import Recorder
        return Recorder(self.network, csv_path, candump_path, node_ids=[self.node_id])

    # --- parameters
    def _parameter_request(self, operation, index, value=0.0):
        name = protocol.PARAMETERS[index]["name"] if 0 <= index < len(protocol.PARAMETERS) else f"index {index}"
        op_code = protocol._code("ParameterOperation", operation)
        send_error = None
        for attempt in range(3):
            with self._condition:
                self._parameter_responses.clear()
            try:
                self.network.send("ParameterRequest", self.node_id, operation=operation, index=index, value=value)
            except BusError as error:
                # The adapter's queue is full (a stalled bus or serial bridge): as a lost
                # request, tried again once the queue has had time to drain.
                send_error = error
                time.sleep(self.parameter_timeout_s)
                continue
            send_error = None

            def answered():
                return any(f.values["operation"] == op_code and f.values["index"] == index
                           for f in self._parameter_responses)
            with self._condition:
                if self._condition.wait_for(answered, self.parameter_timeout_s):
                    response = next(f for f in self._parameter_responses
                                    if f.values["operation"] == op_code and f.values["index"] == index)
                    break
        else:
            if send_error is not None:
                raise send_error
            self.wait_heartbeat()
            state, faults = self._context()
            raise NoResponse(f"node {self.node_id}: no ParameterResponse to {operation} {name} after 3 tries "
                             f"({self._describe()})", state, faults)
        status = protocol.VALUE_TABLES["ParameterStatus"].get(response.values["status"], "unknown")
        if status != "ok":
            state, faults = self._context()
            hint = {
                "not_while_enabled": "disable the drive first",
                "out_of_range": "see the range in `kiwidrive params dump`",
                "unknown_index": "see `kiwidrive params dump` for the indices",
                "storage_failed": "the drive's flash refused the write",
                "inconsistent": "the new value contradicts another parameter",
                "busy": "the drive is writing its flash: ask again in a moment",
            }.get(status, "")
            raise ParameterRefused(f"node {self.node_id}: {operation} {name}"
                                   + (f" = {value:g}" if operation == "write" else "")
                                   + f" refused: {status}" + (f" ({hint})" if hint else "")
                                   + f"; {self._describe()}", status, name, state, faults)
        return response.values["value"]


class Parameters:
    """drive.params: read, write, save, restore defaults, dump, backup and restore to JSON."""

    def __init__(self, drive):
        self._drive = drive

    @staticmethod
    def _value(entry, raw):
        return int(round(raw)) if entry["integer"] else round(raw, 3)

    def read(self, name):
        entry = protocol.parameter(name)
        return self._value(entry, self._drive._parameter_request("read", entry["index"]))

    def write(self, name, value):
        entry = protocol.parameter(name)
        return self._value(entry, self._drive._parameter_request("write", entry["index"], float(value)))

    def save(self):
        self._drive._parameter_request("save", 0)

    def restore_defaults(self):
        self._drive._parameter_request("restore_defaults", 0)

    def dump(self):
        return {entry["name"]: self.read(entry["index"]) for entry in protocol.PARAMETERS}

    __getitem__ = read
    __setitem__ = write

    def backup(self, path):
        """Writes every parameter to a JSON file; returns the values."""
        values = self.dump()
        with open(path, "w", encoding="utf-8") as stream:
            json.dump({"node_id": self._drive.node_id, "parameters": values}, stream, indent=2)
            stream.write("\n")
        return values

    def restore(self, path, save=False):
        """Writes the parameters of a backup that differ from the drive's values
        (node_id last and only when it differs), optionally saves."""
        with open(path, encoding="utf-8") as stream:
            values = json.load(stream)["parameters"]
        for name in values:
            protocol.parameter(name)  # an unknown name fails before anything is written
        # Reads are cheap; a write makes the drive re-apply its parameters.
        current = self.dump()
        for name, value in values.items():
            if name != "node_id" and abs(current[name] - value) > 0.0005:
                self.write(name, value)
        if save:
            self.save()
        if "node_id" in values and values["node_id"] != self._drive.node_id:
            self.write("node_id", values["node_id"])
        return values
