"""aim-mav: indoor drone tracking by the sound of its propellers, bridged to MAVLink.

The method is AIM (Sun et al.); see README.md and DESIGN.md for the data flow:
audio source -> front end -> tracker -> sinks (MAVLink, tlog, CSV, plots).
"""

from aim_mav.errors import AimError, AudioFormatError, ConfigError, LinkError
from aim_mav.records import MOTIONS, BpfEstimate, DoaEstimate, Estimate, Observation

__version__ = "0.1.0"

__all__ = [
    "AimError",
    "AudioFormatError",
    "ConfigError",
    "LinkError",
    "MOTIONS",
    "BpfEstimate",
    "DoaEstimate",
    "Estimate",
    "Observation",
    "__version__",
]
