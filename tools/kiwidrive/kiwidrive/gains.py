"""A gain set over CAN into the drive's parameter store (firmware gain_upload.hpp).

read_gain_file() reads what `kiwi-gains --gain-file` writes; payload() packs
it as the drive takes it (format 2, firmware gain_payload.hpp): format, value
count, control period in µs and the layout signature of the file's names and
sizes, then every value as a little-endian float32 in the file's order (the
order kiwi-gains writes, that of visit_fields()).
drive.gains.upload() begins a transfer with the payload's size and CRC-32,
sends the payload six bytes a GainUploadData frame a window at a time, asks
the drive where it stands after each window and goes on from the first frame
it lacks (a lost frame costs a window, not the transfer), then commits: the
drive checks and stores the set, or refuses it with a reason.
"""

import struct
import zlib

from . import protocol
from .capture import FRAME_BYTES
from .errors import KiwidriveError, NoResponse

FORMAT = 2
VALUE_COUNT = 273      # control::packed_gain_count(), firmware kGainValueCount
PI_PERIOD_INDEX = 239  # pi.ts_s, after the MIMO controller's values
# Firmware kGainLayoutSignature, the layout_signature() of visit_fields() (the
# test GainLayout holds the two together).
LAYOUT_SIGNATURE = 0xDCC89A75
SLOT = 3               # the gain_set value that selects the uploaded set
WINDOW_FRAMES = 32     # the frames the drive takes in one CAN poll (AppConfig.max_frames_per_poll)
TRIES = 3  # requests before NoResponse: a frame can be lost, a drive in HIL answer late

HINTS = {
    "crc_mismatch": "frames were corrupted on the way: upload again",
    "format_version": "the drive's firmware takes another payload format: use its kiwidrive and kiwi-gains",
    "size": "the payload is not the size the drive's firmware takes",
    "dimensions": "the gain set has another number of values than the drive's controller",
    "not_finite": "the gain file holds NaN or infinity: design it again",
    "rate_mismatch": "the gains are for another control rate: run kiwi-gains with --rate of the drive's tick",
    "controller": "this drive's controller runs compiled-in gains only (fixed point): rebuild and flash instead",
    "slot": f"the drive has one upload slot, gain_set {SLOT}",
    "incomplete": "frames were lost: upload again",
    "not_while_enabled": "disable the drive first (switched_on or below)",
    "storage_failed": "the drive's flash refused the write",
    "no_transfer": "the transfer was ended (refused or aborted): upload again",
    "busy": "the drive is writing its flash (a parameter save or another commit): ask again in a moment",
    "layout": "the gain file's fields (names, order, sizes) are not those of the drive's firmware: design the "
              "set with the kiwi-gains of the drive's firmware release",
    "out_of_limits": "a limit or resistance in the set is zero or negative, or its current limit is above "
                     "the drive's over_current_a: design the set for this drive's parameters",
}


class GainUploadError(KiwidriveError):
    """The drive refused the gain set, or the transfer could not be completed."""

    def __init__(self, message, reason=None, state=None, faults=()):
        super().__init__(message, state, faults)
        self.reason = reason


def read_gain_file(path):
    """[(name, [values])] of a gain file, in its order."""
    fields = []
    with open(path, encoding="utf-8") as stream:
        for number, line in enumerate(stream, 1):
            words = line.split("#", 1)[0].split()
            if not words:
                continue
            try:
                fields.append((words[0], [float(word) for word in words[1:]]))
            except ValueError as error:
                raise ValueError(f"{path}:{number}: {error}") from None
    return fields


def layout_signature(layout):
    """The signature of [(name, size)] as the firmware computes it (kiwi/protocol/layout_signature.hpp):
    FNV-1a, 32 bit, over "name:size/" of every field in order."""
    signature = 0x811C9DC5
    for name, size in layout:
        for byte in f"{name}:{size}/".encode():
            signature = ((signature ^ byte) * 0x01000193) & 0xFFFFFFFF
    return signature


def payload(fields):
    """The drive's payload of a gain file's fields."""
    values = [value for _, field in fields for value in field]
    starts, at = {}, 0
    for name, field in fields:
        starts[name] = at
        at += len(field)
    if len(values) != VALUE_COUNT or starts.get("mimo.ts_s") != 0 or starts.get("pi.ts_s") != PI_PERIOD_INDEX:
        raise ValueError(f"not a gain file of kiwi-gains for this drive: {len(values)} values "
                         f"(the drive takes {VALUE_COUNT}, mimo.ts_s first, pi.ts_s at value {PI_PERIOD_INDEX})")
    signature = layout_signature((name, len(field)) for name, field in fields)
    if signature != LAYOUT_SIGNATURE:
        raise ValueError(f"the gain file's fields (names, order, sizes) are not those of this drive's firmware: "
                         f"layout signature {signature:#010x}, the firmware takes {LAYOUT_SIGNATURE:#010x}; "
                         f"design the set with the kiwi-gains of the same release")
    period_us = round(values[0] * 1e6)
    return struct.pack(f"<HHII{VALUE_COUNT}f", FORMAT, VALUE_COUNT, period_us, signature, *values)


class GainUploader:
    """drive.gains: upload a gain set and ask which one the drive runs."""

    def __init__(self, drive, timeout_s=1.0, max_rounds=None):
        self._drive = drive
        self.timeout_s = timeout_s
        self.max_rounds = max_rounds
        self.rounds = 0  # status requests of the last upload
        self._request_id = 0

    def _exchange(self, operation, take, values):
        """Sends a GainUploadRequest up to TRIES times (every operation may be repeated: the same
        begin resumes, a repeated commit is answered once the set is written); take's first value
        from an answer to this request. Its request_id, echoed by the drive, tells a late answer to
        an earlier request apart; the repeats of one request share it."""
        self._request_id = self._request_id % 15 + 1  # 1..15: the drive's own frames carry 0
        request_id = self._request_id

        def answer_to_this(frame):
            return take(frame) if frame.values.get("request_id") == request_id else None
        for _ in range(TRIES):
            answer = self._drive.exchange(
                lambda: self._drive.network.send("GainUploadRequest", self._drive.node_id, operation=operation,
                                                 request_id=request_id, **values), answer_to_this, self.timeout_s)
            if answer is not None:
                return answer
        return None

    def _ask(self, operation, **values):
        """Sends a GainUploadRequest; the GainUploadStatus that answers it."""
        def take(frame):
            return dict(frame.values) if frame.name == "GainUploadStatus" else None
        status = self._exchange(operation, take, values)
        if status is None:
            raise NoResponse(f"node {self._drive.node_id}: no GainUploadStatus to {operation} after {TRIES} "
                             f"requests of {self.timeout_s:g} s ({self._drive._describe()})")
        return _named(status)

    def status(self):
        return self._ask("status")

    def in_use(self):
        """The gain set the drive runs (GainSetInUse): gain_set, uploaded, format, payload_crc."""
        def take(frame):
            return dict(frame.values) if frame.name == "GainSetInUse" else None
        values = self._exchange("status", take, {})
        if values is None:
            raise NoResponse(f"node {self._drive.node_id}: no GainSetInUse within {self.timeout_s:g} s")
        return values

    def _refused(self, operation, status):
        reason = status["reason"]
        state, faults = self._drive._context()
        return GainUploadError(f"node {self._drive.node_id}: gain upload {operation} refused: {reason}"
                               + (f" ({HINTS[reason]})" if reason in HINTS else ""), reason, state, faults)

    def upload(self, data, slot=SLOT):
        """Uploads payload bytes into slot; the CRC-32 the drive stored. GainUploadError when refused."""
        data = bytes(data)
        crc = zlib.crc32(data)
        frames = (len(data) + FRAME_BYTES - 1) // FRAME_BYTES
        status = self._ask("begin", slot=slot, size_bytes=len(data), crc32=crc)
        if status["state"] != "receiving":
            raise self._refused("begin", status)
        limit = self.max_rounds if self.max_rounds is not None else 10 + 2 * (frames // WINDOW_FRAMES)
        self.rounds = 0
        next_frame = status["next_frame"]
        while next_frame < frames:
            if self.rounds >= limit:
                raise GainUploadError(f"node {self._drive.node_id}: gain upload stuck at frame {next_frame} of "
                                      f"{frames} after {self.rounds} windows; is the bus overloaded?")
            for index in range(next_frame, min(next_frame + WINDOW_FRAMES, frames)):
                chunk = data[index * FRAME_BYTES:(index + 1) * FRAME_BYTES].ljust(FRAME_BYTES, b"\0")
                self._drive.network.send("GainUploadData", self._drive.node_id, frame_index=index,
                                         **{f"byte_{i}": chunk[i] for i in range(FRAME_BYTES)})
            status = self.status()
            self.rounds += 1
            if status["state"] != "receiving":
                raise self._refused("transfer", status)
            next_frame = status["next_frame"]
        status = self._ask("commit")
        if status["state"] != "stored":
            raise self._refused("commit", status)
        return crc

    def upload_file(self, path, slot=SLOT):
        """Uploads a gain file of kiwi-gains; the CRC-32 the drive stored."""
        return self.upload(payload(read_gain_file(path)), slot)


def _named(status):
    status["state"] = protocol.VALUE_TABLES["GainUploadState"].get(status["state"], f"unknown {status['state']}")
    status["reason"] = protocol.VALUE_TABLES["GainUploadReason"].get(status["reason"],
                                                                     f"unknown {status['reason']}")
    return status
