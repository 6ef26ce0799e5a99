"""Audio sources: recordings on disk (manifest + WAVs) and, with [live], capture devices.

Importing this package loads no sounddevice: live capture imports it when a stream opens.
"""

from aim_mav.audio.devices import DeviceError
from aim_mav.audio.live import (
    ArrayCapture,
    CaptureGap,
    CaptureStats,
    CaptureWindow,
    SiteCapture,
    open_site_capture,
)
from aim_mav.audio.recording import Recording, open_recording, read_wav, write_wav

__all__ = [
    "Recording",
    "open_recording",
    "read_wav",
    "write_wav",
    "ArrayCapture",
    "SiteCapture",
    "CaptureWindow",
    "CaptureGap",
    "CaptureStats",
    "open_site_capture",
    "DeviceError",
]
