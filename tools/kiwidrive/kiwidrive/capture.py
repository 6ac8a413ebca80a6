"""The drive's capture buffer over CAN: download, and the record kiwi-ident reads.

The drive's capture image is a 12-byte header (CaptureData frames 0 and 1:
state, CRC ready, excitation result, capture id, ticks per sample, sample
count, CRC-32 of the samples) followed by 18 bytes a sample, six bytes a
frame. drive.capture.download() asks for the header, then for the samples
from the first frame it lacks: the drive sends the next 64 frames, and a
frame that does not arrive is asked for again from where it was lost. The
reassembled samples must match the header's CRC-32. Frames of another
capture, beyond its end or already held are counted (ignored_frames) and
never stored.

drive.capture.excite() starts an excitation the drive runs itself
(operation enabled in open_loop_voltage mode; keep streaming voltages, the
command timeout applies). Capture.write_csv() writes the CSV of
ident/include/kiwi/ident/capture.hpp (`kiwi-ident commission|fit|validate`).
"""

import struct
import threading
import time
import zlib

from .errors import KiwidriveError, NoResponse

SAMPLE_BYTES = 18
FRAME_BYTES = 6
FRAMES_PER_SAMPLE = SAMPLE_BYTES // FRAME_BYTES
HEADER_FRAMES = 2
READ_WINDOW_FRAMES = 64  # what one read sends (firmware capture_download.hpp)
STATES = {0: "idle", 1: "recording", 2: "complete"}
RESULTS = {0: "none", 1: "running", 2: "done", 3: "fault", 4: "over_current", 5: "excursion",
           6: "stopped_by_host"}
PHASES = ("commissioning", "electrical", "blocks", "floor", "validation")
CSV_HEADER = ("phase,period_s,voltage_1_v,voltage_2_v,voltage_3_v,current_1_a,current_2_a,current_3_a,"
              "encoder_1_counts,encoder_2_counts,encoder_3_counts")


class CaptureError(KiwidriveError):
    """The capture could not be downloaded intact, or the drive refused an excitation."""


def parse_header(data):
    """The header's values from its 12 bytes."""
    state, crc_ready, result, capture_id, ticks, _, count, crc = struct.unpack("<6BHI", bytes(data))
    return {"state": STATES.get(state, f"unknown {state}"), "crc_ready": bool(crc_ready),
            "excitation": RESULTS.get(result, f"unknown {result}"), "capture_id": capture_id,
            "ticks_per_sample": ticks, "sample_count": count, "crc32": crc}


class Capture:
    """A downloaded capture: per sample the applied voltages [V], the motor
    currents [A] and the encoder increments [counts], channels 1..3."""

    def __init__(self, capture_id, data):
        self.capture_id = capture_id
        self.ticks_per_sample = 1
        self.excitation = "none"
        self.samples = []
        for at in range(0, len(data), SAMPLE_BYTES):
            values = struct.unpack_from("<9h", data, at)
            self.samples.append(([v / 1000.0 for v in values[0:3]], [v / 1000.0 for v in values[3:6]],
                                 list(values[6:9])))

    def __len__(self):
        return len(self.samples)

    def write_csv(self, path, phase, period_s, comments=(), append=False):
        """Writes (or appends) the samples as one phase of a kiwi-ident capture file."""
        if phase not in PHASES:
            raise ValueError(f"phase {phase!r} is none of {', '.join(PHASES)}")
        with open(path, "a" if append else "w", encoding="utf-8") as out:
            for comment in comments:
                out.write(f"# {comment}\n")
            if not append:
                out.write(CSV_HEADER + "\n")
            for voltage, current, increment in self.samples:
                fields = [phase, f"{period_s:.9g}"] + [f"{v:.9g}" for v in voltage + current] + \
                    [str(n) for n in increment]
                out.write(",".join(fields) + "\n")


class CaptureReader:
    """drive.capture: the capture's status and its download."""

    def __init__(self, drive, window_timeout_s=0.25, max_requests=None):
        self._drive = drive
        self.window_timeout_s = window_timeout_s
        self.max_requests = max_requests
        self.ignored_frames = 0
        self.requests = 0

    def _send(self, operation, **values):
        self._drive.network.send("CaptureRequest", self._drive.node_id, operation=operation, **values)

    def status(self, timeout_s=1.0, tries=3):
        """The capture header's values (state, crc_ready, excitation, capture_id, ticks_per_sample,
        sample_count, crc32). Asks up to `tries` times, timeout_s each: a request or an answer can be
        lost on a busy bus, and a drive whose CAN poll runs once per HIL sample answers late when
        the plant stalls."""
        parts = {}

        def take(frame):
            if frame.name == "CaptureData" and frame.values["frame_index"] < HEADER_FRAMES:
                index = frame.values["frame_index"]
                if index == 0:
                    parts.clear()  # a new header begins
                parts[index] = bytes(frame.values[f"byte_{i}"] for i in range(FRAME_BYTES))
                if len(parts) == HEADER_FRAMES:
                    return parse_header(parts[0] + parts[1])
            return None
        for _ in range(tries):
            header = self._drive.exchange(lambda: self._send("status"), take, timeout_s)
            if header is not None:
                return header
        raise NoResponse(f"node {self._drive.node_id}: no capture header after {tries} requests of "
                         f"{timeout_s:g} s ({self._drive._describe()})")

    def wait_complete(self, timeout_s=30.0):
        """Waits until the capture is complete and its CRC computed; the header's values."""
        deadline = time.monotonic() + timeout_s
        while True:
            values = self.status()
            if values["state"] == "complete" and values["crc_ready"]:
                return values
            if values["state"] == "idle":
                raise CaptureError(f"node {self._drive.node_id}: the drive holds no capture (nothing recorded yet)")
            if time.monotonic() > deadline:
                raise CaptureError(f"node {self._drive.node_id}: the capture is still {values['state']} "
                                   f"after {timeout_s:g} s")
            time.sleep(0.05)

    def excite(self, waveform, target, amplitude_v, duration_ms, ticks_per_sample=1):
        """Starts an excitation: waveform steps|prbs|chirp|motion|pulses|host on target (a motor 0..2,
        3 all; motion: body axis 0 xi, 1 eta, 2 zeta; pulses: every motor in turn)."""
        self._send("excite", waveform=waveform, target=target, amplitude_v=amplitude_v, duration_ms=duration_ms,
                   ticks_per_sample=ticks_per_sample)

    def wait_excitation(self, timeout_s):
        """Waits while the excitation has not started or is running, at most timeout_s;
        the last header's values (their "excitation" says how it ended, or "running")."""
        deadline = time.monotonic() + timeout_s
        values = self.status()
        while values["excitation"] in ("none", "running") and time.monotonic() < deadline:
            time.sleep(0.1)
            values = self.status()
        return values

    def abort(self):
        self._send("abort")

    def download(self, timeout_s=30.0):
        """The complete capture, CRC-checked; CaptureError when it cannot be had intact."""
        status = self.wait_complete(timeout_s)
        self.requests = self.ignored_frames = 0  # this download's
        capture_id = status["capture_id"]
        end = HEADER_FRAMES + status["sample_count"] * FRAMES_PER_SAMPLE
        data = bytearray((end - HEADER_FRAMES) * FRAME_BYTES)
        have = bytearray(end)
        have[:HEADER_FRAMES] = b"\x01" * HEADER_FRAMES
        progress = {"frames": 0}
        arrived = threading.Condition()

        def on_frame(frame):
            if frame.name != "CaptureData":
                return
            index = frame.values["frame_index"]
            if index < HEADER_FRAMES:
                return  # a header: status() reads those
            with arrived:
                if index >= end or have[index]:
                    self.ignored_frames += 1
                    return
                v = frame.values
                at = (index - HEADER_FRAMES) * FRAME_BYTES
                data[at:at + FRAME_BYTES] = bytes(v[f"byte_{i}"] for i in range(FRAME_BYTES))
                have[index] = 1
                progress["frames"] += 1
                arrived.notify_all()

        remove = self._drive.on_frame(on_frame)
        limit = self.max_requests if self.max_requests is not None else 20 + 2 * (end // READ_WINDOW_FRAMES)
        try:
            first_missing = HEADER_FRAMES
            while first_missing < end:
                if self.requests >= limit:
                    raise CaptureError(f"node {self._drive.node_id}: capture {capture_id} incomplete after "
                                       f"{self.requests} requests (frame {first_missing} of {end} missing; "
                                       f"is the bus overloaded?)")
                self._send("read", capture_id=capture_id, first_frame=first_missing)
                self.requests += 1
                window_end = min(first_missing + READ_WINDOW_FRAMES, end)
                with arrived:
                    # The drive sends one window; wait while its frames keep coming.
                    while True:
                        seen = progress["frames"]
                        done = arrived.wait_for(lambda: all(have[first_missing:window_end]), self.window_timeout_s)
                        if done or progress["frames"] == seen:
                            break
                    while first_missing < end and have[first_missing]:
                        first_missing += 1
        finally:
            remove()
        crc = zlib.crc32(bytes(data))
        if crc != status["crc32"]:
            raise CaptureError(f"node {self._drive.node_id}: capture {capture_id} CRC {crc:#010x} does not match "
                               f"the drive's {status['crc32']:#010x}; download it again")
        capture = Capture(capture_id, bytes(data))
        capture.ticks_per_sample = status["ticks_per_sample"]
        capture.excitation = status["excitation"]
        return capture
