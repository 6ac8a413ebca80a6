"""Frame codec over the generated protocol table (protocol_table.py).

Nothing here knows a frame by heart: identifiers, bit positions, scaling,
ranges, value names, fault bits and parameters all come from the table that
firmware/protocol/generate_python.py writes from protocol.json.
"""

from . import protocol_table as table

NODE_ID_MIN = table.NODE_ID["min"]
NODE_ID_MAX = table.NODE_ID["max"]
DEFAULT_NODE_ID = table.NODE_ID["default"]
# An identifier is base + node id: the mask keeps the base (the message's block).
NODE_ID_MASK = (1 << NODE_ID_MAX.bit_length()) - 1
BASE_ID_MASK = 0x7FF & ~NODE_ID_MASK
VALUE_TABLES = table.VALUE_TABLES
FAULT_BITS = table.FAULT_BITS
PARAMETERS = table.PARAMETERS
PARAMETERS_BY_NAME = {p["name"]: p for p in PARAMETERS}
BITRATE_BIT_S = table.BITRATE_BIT_S


class ProtocolError(ValueError):
    """A value that the protocol cannot carry, or a frame that does not decode."""


def _code(table_name, name):
    for code, text in VALUE_TABLES[table_name].items():
        if text == name:
            return code
    names = ", ".join(VALUE_TABLES[table_name].values())
    raise ProtocolError(f"{name!r} is no {table_name} (one of: {names})")


def state_code(name):
    return _code("DriveState", name)


def state_name(code):
    return VALUE_TABLES["DriveState"].get(code, f"unknown state {code}")


def mode_code(name):
    return _code("DriveMode", name)


def command_code(name):
    return _code("StateCommandCode", name)


def fault_names(fault_bits):
    """The names of the set bits of a Heartbeat's fault_bits, lowest bit first."""
    return [FAULT_BITS.get(bit, f"bit_{bit}") for bit in range(16) if fault_bits >> bit & 1]


class Signal:
    __slots__ = ("name", "start", "length", "signed", "factor", "offset", "raw_min", "raw_max", "unit", "values")

    def __init__(self, entry):
        for key in self.__slots__:
            setattr(self, key, entry[key])

    @property
    def minimum(self):
        return self.raw_min * self.factor + self.offset

    @property
    def maximum(self):
        return self.raw_max * self.factor + self.offset

    def raw(self, physical):
        if isinstance(physical, str):
            if self.values is None:
                raise ProtocolError(f"{self.name} takes a number, not {physical!r}")
            return _code(self.values, physical)
        raw = round((physical - self.offset) / self.factor)
        if not self.raw_min <= raw <= self.raw_max:
            raise ProtocolError(f"{self.name} = {physical} outside {self.minimum:g} .. {self.maximum:g} {self.unit}".rstrip())
        return raw

    def physical(self, raw):
        if self.factor == 1.0 and self.offset == 0.0:
            return raw
        return raw * self.factor + self.offset


class Message:
    def __init__(self, entry):
        self.name = entry["name"]
        self.base = entry["base"]
        self.dlc = entry["dlc"]
        self.sender = entry["sender"]
        self.period_parameter = entry["period_parameter"]
        self.signals = [Signal(s) for s in entry["signals"]]

    def frame_id(self, node_id):
        if not NODE_ID_MIN <= node_id <= NODE_ID_MAX:
            raise ProtocolError(f"node id {node_id} outside {NODE_ID_MIN}..{NODE_ID_MAX}")
        return self.base + node_id

    def encode(self, **values):
        """Payload bytes; unnamed signals are zero (or their minimum when zero is out of range)."""
        unknown = set(values) - {s.name for s in self.signals}
        if unknown:
            raise ProtocolError(f"{self.name} has no signal {', '.join(sorted(unknown))}")
        word = 0
        for signal in self.signals:
            if signal.name in values:
                raw = signal.raw(values[signal.name])
            else:
                raw = min(max(0, signal.raw_min), signal.raw_max)
            word |= (raw & ((1 << signal.length) - 1)) << signal.start
        return word.to_bytes(8, "little")[: self.dlc]

    def decode(self, data):
        """Physical values by signal name; ProtocolError for a wrong length or a raw value out of range."""
        if len(data) != self.dlc:
            raise ProtocolError(f"{self.name}: {len(data)} data bytes, expected {self.dlc}")
        word = int.from_bytes(bytes(data).ljust(8, b"\0"), "little")
        values = {}
        for signal in self.signals:
            raw = (word >> signal.start) & ((1 << signal.length) - 1)
            if signal.signed and raw >> (signal.length - 1):
                raw -= 1 << signal.length
            if not signal.raw_min <= raw <= signal.raw_max:
                raise ProtocolError(f"{self.name}.{signal.name}: raw {raw} outside {signal.raw_min}..{signal.raw_max}")
            values[signal.name] = signal.physical(raw)
        return values


MESSAGES = {entry["name"]: Message(entry) for entry in table.MESSAGES}
_BY_BASE = {message.base: message for message in MESSAGES.values()}


def identify(arbitration_id):
    """(Message, node id) of a kiwidrive identifier, or (None, None)."""
    message = _BY_BASE.get(arbitration_id & BASE_ID_MASK)
    if message is None or (arbitration_id & NODE_ID_MASK) > NODE_ID_MAX:
        return None, None
    return message, arbitration_id & NODE_ID_MASK


def parameter(name_or_index):
    """The parameter table entry for a name or an index."""
    if isinstance(name_or_index, int):
        if 0 <= name_or_index < len(PARAMETERS):
            return PARAMETERS[name_or_index]
        raise ProtocolError(f"no parameter index {name_or_index} (0..{len(PARAMETERS) - 1})")
    try:
        return PARAMETERS_BY_NAME[name_or_index]
    except KeyError:
        raise ProtocolError(f"no parameter {name_or_index!r} (see `kiwidrive params dump`)") from None


def frame_bits(dlc):
    """Worst-case bits on the wire of a standard data frame (docs/protocol.md, Rates and bus load)."""
    return 47 + 8 * dlc + (34 + 8 * dlc - 1) // 4
