"""Exceptions a user can act on; each carries the drive's last decoded state."""


class KiwidriveError(Exception):
    """Base class. state is the drive state name of the last heartbeat (None
    when none arrived), faults the latched fault names."""

    def __init__(self, message, state=None, faults=()):
        super().__init__(message)
        self.state = state
        self.faults = list(faults)


class NoHeartbeat(KiwidriveError):
    """No Heartbeat from the node: it is not powered, has another node id, or the bus is down."""


class TransitionRefused(KiwidriveError):
    """The drive did not reach the state a command asks for."""


class ParameterRefused(KiwidriveError):
    """The drive answered a ParameterRequest with a status other than ok."""

    def __init__(self, message, status, parameter, state=None, faults=()):
        super().__init__(message, state, faults)
        self.status = status
        self.parameter = parameter


class NoResponse(KiwidriveError):
    """The drive sent heartbeats but did not answer a request."""


class BusError(KiwidriveError):
    """The CAN interface could not be opened or refused a frame."""
