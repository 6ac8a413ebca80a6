"""Recording the bus to disk: a CSV of decoded kiwidrive frames and a
candump -L compatible log of every raw frame (replayable with canplayer)."""

import csv
import threading

from .protocol import MESSAGES

CSV_COLUMNS = ["timestamp_s", "node_id", "message"] + [
    f"{message.name}.{signal.name}" for message in MESSAGES.values() for signal in message.signals]


def candump_line(msg, channel):
    """One frame in candump -L format: (seconds.micro) channel ID#DATA."""
    ident = f"{msg.arbitration_id:08X}" if msg.is_extended_id else f"{msg.arbitration_id:03X}"
    return f"({msg.timestamp:.6f}) {channel} {ident}#{bytes(msg.data).hex().upper()}\n"


def csv_row(frame):
    row = {"timestamp_s": f"{frame.timestamp:.6f}", "node_id": frame.node_id, "message": frame.name}
    for signal, value in frame.values.items():
        row[f"{frame.name}.{signal}"] = f"{value:.6g}" if isinstance(value, float) else value
    return row


class Recorder:
    """Records a Network's traffic while open (context manager).

    csv_path gets one row per decoded frame (of node_ids, or all nodes when
    None); candump_path gets every frame on the bus."""

    def __init__(self, network, csv_path=None, candump_path=None, node_ids=None):
        self.network = network
        self.node_ids = None if node_ids is None else set(node_ids)
        self._lock = threading.Lock()
        self._csv_file = open(csv_path, "w", newline="", encoding="utf-8") if csv_path else None
        self._csv = csv.DictWriter(self._csv_file, CSV_COLUMNS) if self._csv_file else None
        if self._csv:
            self._csv.writeheader()
        self._candump = open(candump_path, "w", encoding="utf-8") if candump_path else None
        self.frames_written = 0
        self._remove = network.add_listener(self._on_message)

    def _on_message(self, msg, frame):
        with self._lock:
            if self._candump:
                self._candump.write(candump_line(msg, self.network.channel.rsplit("/", 1)[-1]))
            if self._csv and frame is not None and (self.node_ids is None or frame.node_id in self.node_ids):
                self._csv.writerow(csv_row(frame))
            self.frames_written += 1

    def close(self):
        self._remove()
        with self._lock:
            for stream in (self._csv_file, self._candump):
                if stream:
                    stream.close()
            self._csv_file = self._candump = self._csv = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
