"""Audio sources: recordings on disk (manifest + WAVs) and, with [live], capture devices.

Importing this package loads no sounddevice: live capture imports it when a stream opens.
The capture classes themselves load on first use, so tracking a recording does not pay
for them at start-up.
"""

from aim_mav.audio.devices import DeviceError
from aim_mav.audio.recording import Recording, open_recording, read_wav, write_wav

_LIVE = ("ArrayCapture", "CaptureGap", "CaptureStats", "CaptureWindow", "SiteCapture", "open_site_capture")

__all__ = [
    "Recording",
    "open_recording",
    "read_wav",
    "write_wav",
    *_LIVE,
    "DeviceError",
]


def __getattr__(name: str):
    if name in _LIVE:
        from aim_mav.audio import live

        return getattr(live, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
