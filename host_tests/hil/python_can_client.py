#!/usr/bin/python3
"""A client written from docs/protocol.md and the DBC alone: python-can
(Debian's python3-can), nothing from kiwidrive.

python-can has no DBC parser, so this script reads the DBC's BO_, SG_ and VAL_
lines itself (little-endian "@1" signals, which is all the DBC uses). It does
exactly what "Driving a drive from a host" in docs/protocol.md says:
  1. waits for the drive's Heartbeat (a fault is reset first),
  2. sends shutdown, switch_on, enable_operation, each time waiting until the
     heartbeat shows the new state (2, 3, 4); it sends no motion frame before,
  3. reacts after --reaction-ms, then sends TwistCommand at 50 Hz with an
     advancing alive counter,
  4. checks that EstimatedTwist reports the commanded twist back and that no
     fault was latched,
  5. commands zero, disables the drive and waits for switched_on.
Durations are drive time, counted in EstimatedTwist frames (10 ms each by
default): in lock-step HIL the drive's clock may run slower than the wall.
Exit status 0 when the twist was reached without a fault, 1 otherwise.

usage: python_can_client.py --can vcan0 --dbc kiwidrive.dbc [--xi 0.3 --eta 0 --omega 0.5]
"""

import argparse
import re
import sys
import time

import can


class Signal:
    def __init__(self, name, start, length, little_endian, signed, factor, offset, minimum, maximum):
        self.name = name
        self.start = start
        self.length = length
        self.little_endian = little_endian
        self.signed = signed
        self.factor = factor
        self.offset = offset
        self.minimum = minimum
        self.maximum = maximum


class Message:
    def __init__(self, frame_id, name, dlc):
        self.frame_id = frame_id
        self.name = name
        self.dlc = dlc
        self.signals = {}

    def encode(self, values):
        raw_word = 0
        for name, signal in self.signals.items():
            physical = values.get(name, 0)
            raw = int(round((physical - signal.offset) / signal.factor))
            if signal.signed and raw < 0:
                raw += 1 << signal.length
            raw_word |= (raw & ((1 << signal.length) - 1)) << signal.start
        return raw_word.to_bytes(8, "little")[: self.dlc]

    def decode(self, data):
        raw_word = int.from_bytes(bytes(data).ljust(8, b"\0"), "little")
        values = {}
        for name, signal in self.signals.items():
            raw = (raw_word >> signal.start) & ((1 << signal.length) - 1)
            if signal.signed and raw >= 1 << (signal.length - 1):
                raw -= 1 << signal.length
            values[name] = raw * signal.factor + signal.offset
        return values


class Dbc:
    BO = re.compile(r"^BO_\s+(\d+)\s+(\w+)\s*:\s*(\d+)\s+\w+")
    SG = re.compile(
        r"^\s*SG_\s+(\w+)\s*(?:\w+\s*)?:\s*(\d+)\|(\d+)@([01])([+-])\s*"
        r"\(\s*([-+0-9.eE]+)\s*,\s*([-+0-9.eE]+)\s*\)\s*\[\s*([-+0-9.eE]+)\s*\|\s*([-+0-9.eE]+)\s*\]"
    )
    VAL = re.compile(r"^VAL_\s+(\d+)\s+(\w+)\s+(.*);")

    def __init__(self, path):
        self.messages = {}
        self.by_id = {}
        self.values = {}  # (message name, signal name) -> {text: number}
        current = None
        with open(path, encoding="utf-8", errors="replace") as stream:
            for line_number, line in enumerate(stream, 1):
                if match := self.BO.match(line):
                    current = Message(int(match.group(1)), match.group(2), int(match.group(3)))
                    self.messages[current.name] = current
                    self.by_id[current.frame_id] = current
                elif match := self.SG.match(line):
                    if current is None:
                        sys.exit(f"{path}:{line_number}: SG_ outside a BO_")
                    if match.group(4) != "1":
                        sys.exit(f"{path}:{line_number}: big-endian signal {match.group(1)} not supported here")
                    current.signals[match.group(1)] = Signal(
                        match.group(1), int(match.group(2)), int(match.group(3)), True, match.group(5) == "-",
                        float(match.group(6)), float(match.group(7)), float(match.group(8)), float(match.group(9)))
                elif match := self.VAL.match(line):
                    message = self.by_id.get(int(match.group(1)))
                    if message is not None:
                        pairs = re.findall(r'(-?\d+)\s+"([^"]*)"', match.group(3))
                        self.values[(message.name, match.group(2))] = {text: int(num) for num, text in pairs}
                elif line.strip() == "":
                    current = None

    def value(self, message, signal, text):
        return self.values[(message, signal)][text]

    def name_of(self, message, signal, number):
        for text, value in self.values.get((message, signal), {}).items():
            if value == int(number):
                return text
        return str(number)


class Client:
    # A drive answers state commands at once; this long only a gone drive stays silent.
    SILENT_DRIVE_S = 5.0

    def __init__(self, bus, dbc):
        self.bus = bus
        self.dbc = dbc
        self.latest = {}
        self.counts = {}
        self.alive = 0
        self.faults_seen = 0
        self.longest_gap_s = 0.0
        self.longest_gap_telemetry = 0

    def send(self, name, **values):
        message = self.dbc.messages[name]
        self.bus.send(can.Message(arbitration_id=message.frame_id, data=message.encode(values), is_extended_id=False))

    def pump(self, seconds):
        deadline = time.monotonic() + seconds
        while (remaining := deadline - time.monotonic()) > 0:
            frame = self.bus.recv(timeout=remaining)
            if frame is None or frame.is_extended_id or frame.is_error_frame:
                continue
            message = self.dbc.by_id.get(frame.arbitration_id)
            if message is not None and len(frame.data) == message.dlc:
                values = message.decode(frame.data)
                self.latest[message.name] = values
                self.counts[message.name] = self.counts.get(message.name, 0) + 1
                if message.name == "Heartbeat":
                    self.faults_seen |= int(values["fault_bits"])

    def state(self):
        heartbeat = self.latest.get("Heartbeat")
        return None if heartbeat is None else self.dbc.name_of("Heartbeat", "state", heartbeat["state"])

    def wait_for_heartbeat(self):
        deadline = time.monotonic() + self.SILENT_DRIVE_S
        while "Heartbeat" not in self.latest and time.monotonic() < deadline:
            self.pump(0.01)
        return "Heartbeat" in self.latest

    def wait_for_state(self, wanted):
        deadline = time.monotonic() + self.SILENT_DRIVE_S
        while self.state() != wanted and time.monotonic() < deadline:
            self.pump(0.01)
        return self.state() == wanted

    def command(self, text, mode="twist"):
        self.send("StateCommand", command=self.dbc.value("StateCommand", "command", text),
                  mode=self.dbc.value("StateCommand", "mode", mode))

    def twist(self, xi, eta, omega):
        self.alive = (self.alive + 1) % 256
        self.send("TwistCommand", xi_dot_m_s=xi, eta_dot_m_s=eta, omega_rad_s=omega, alive_counter=self.alive)

    def stream(self, xi, eta, omega, drive_seconds, telemetry_period_s):
        """Sends the twist at 50 Hz for drive_seconds of drive time; returns the EstimatedTwist seen."""
        seen = []
        first = self.counts.get("EstimatedTwist", 0)
        wall_limit = time.monotonic() + 20.0 * drive_seconds + 2.0 * self.SILENT_DRIVE_S
        last_send = None
        while (self.counts.get("EstimatedTwist", 0) - first) * telemetry_period_s < drive_seconds:
            now = time.monotonic()
            if now > wall_limit:
                return None
            self.twist(xi, eta, omega)
            telemetry = self.counts.get("EstimatedTwist", 0)
            if last_send is not None:
                # Why a command_timeout latched, if one does: the client late
                # in wall time, or drive time passing faster than the wall.
                self.longest_gap_s = max(self.longest_gap_s, now - last_send[0])
                self.longest_gap_telemetry = max(self.longest_gap_telemetry, telemetry - last_send[1])
            last_send = (now, telemetry)
            self.pump(0.02)
            if self.counts.get("EstimatedTwist", 0) != telemetry:
                seen.append(self.latest["EstimatedTwist"])
        return seen


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--can", default="vcan0")
    parser.add_argument("--dbc", required=True)
    parser.add_argument("--xi", type=float, default=0.3)
    parser.add_argument("--eta", type=float, default=0.0)
    parser.add_argument("--omega", type=float, default=0.5)
    parser.add_argument("--seconds", type=float, default=3.0, help="drive time of the twist stream")
    parser.add_argument("--reaction-ms", type=float, default=40.0,
                        help="wall time between seeing operation_enabled and the first motion frame")
    parser.add_argument("--telemetry-period-ms", type=float, default=10.0, help="twist_period_ms of the drive")
    parser.add_argument("--tolerance", type=float, default=0.03, help="per twist component, in its unit")
    args = parser.parse_args()

    dbc = Dbc(args.dbc)
    for required in ("Heartbeat", "StateCommand", "TwistCommand", "EstimatedTwist"):
        if required not in dbc.messages:
            sys.exit(f"{args.dbc}: no message {required}")
    # The kernel passes only the two frames this client reads: a client that a
    # busy machine descheduled for seconds still has them queued.
    listened = [{"can_id": dbc.messages[name].frame_id, "can_mask": 0x7FF} for name in ("Heartbeat", "EstimatedTwist")]
    bus = can.interface.Bus(channel=args.can, interface="socketcan", can_filters=listened)
    client = Client(bus, dbc)
    try:
        if not client.wait_for_heartbeat():
            print("python-can client: no Heartbeat from the drive")
            return 1
        print(f"python-can client: drive is in {client.state()}")
        if client.state() == "fault":
            client.command("fault_reset")
            if not client.wait_for_state("switch_on_disabled"):
                print("python-can client: fault_reset did not clear the fault")
                return 1
            print("python-can client: fault_reset -> switch_on_disabled")
        for command, wanted in (("shutdown", "ready_to_switch_on"), ("switch_on", "switched_on"),
                                ("enable_operation", "operation_enabled")):
            client.command(command)
            if not client.wait_for_state(wanted):
                print(f"python-can client: after {command} the drive is in {client.state()}, not {wanted}")
                return 1
            print(f"python-can client: {command} -> {wanted}")
        client.faults_seen = 0
        time.sleep(args.reaction_ms / 1000.0)
        samples = client.stream(args.xi, args.eta, args.omega, args.seconds, args.telemetry_period_ms / 1000.0)
        if samples is None:
            print("python-can client: the drive stopped reporting EstimatedTwist")
            return 1
        samples = samples[len(samples) // 2:]  # the second half: past the acceleration ramp
        client.stream(0.0, 0.0, 0.0, 0.25, args.telemetry_period_ms / 1000.0)
        faults = client.faults_seen
        client.command("disable_operation")
        client.wait_for_state("switched_on")
        if not samples:
            print("python-can client: no EstimatedTwist received")
            return 1
        reached = {name: sum(s[name] for s in samples) / len(samples)
                   for name in ("xi_dot_m_s", "eta_dot_m_s", "omega_rad_s")}
        wanted = {"xi_dot_m_s": args.xi, "eta_dot_m_s": args.eta, "omega_rad_s": args.omega}
        print("python-can client: commanded " + ", ".join(f"{k}={v:+.3f}" for k, v in wanted.items()))
        print("python-can client: reported  " + ", ".join(f"{k}={v:+.3f}" for k, v in reached.items()))
        print(f"python-can client: final state {client.state()}, fault_bits seen while driving {faults:#06x}")
        print(f"python-can client: longest gap between motion frames {client.longest_gap_s * 1e3:.0f} ms wall, "
              f"{client.longest_gap_telemetry} EstimatedTwist frames")
        if faults != 0:
            print("python-can client: a fault was latched while streaming")
            return 1
        if all(abs(reached[k] - wanted[k]) <= args.tolerance for k in wanted):
            print("python-can client: twist reached")
            return 0
        print("python-can client: twist NOT reached")
        return 1
    finally:
        bus.shutdown()


if __name__ == "__main__":
    sys.exit(main())
