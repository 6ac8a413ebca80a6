"""kiwidrive: host library for the kiwidrive motor controller (CAN).

    import kiwidrive
    with kiwidrive.Drive(channel="vcan0", node_id=1) as drive:
        drive.enable("twist")
        drive.twist(0.3, 0.0, 0.5)
        print(drive.telemetry.twist, drive.faults)
"""

from . import capture
from .capture import Capture, CaptureError, CaptureReader
from .drive import Drive, Frame, Network, Telemetry
from .errors import BusError, KiwidriveError, NoHeartbeat, NoResponse, ParameterRefused, TransitionRefused
from .gains import GainUploader, GainUploadError
from .protocol import ProtocolError
from .recorder import Recorder

__all__ = ["Drive", "Network", "Frame", "Telemetry", "Recorder", "KiwidriveError", "NoHeartbeat",
           "TransitionRefused", "ParameterRefused", "NoResponse", "BusError", "ProtocolError", "Capture",
           "CaptureError", "CaptureReader", "GainUploader", "GainUploadError", "capture"]
__version__ = "0.1.0"
