"""The plain records that cross stage boundaries.

Front end -> tracker: :class:`Observation` (one per array per window).
Tracker -> sinks (MAVLink bridge, CSV, plots): :class:`Estimate`.

This module imports nothing from the stages, so every stage may import it.
Angles are radians here; degrees appear only in files and on the command line.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

__all__ = [
    "MOTIONS",
    "Motion",
    "TrackStatus",
    "BpfEstimate",
    "DoaEstimate",
    "EchoArrival",
    "Observation",
    "Estimate",
]

Motion = Literal["hover", "yaw", "horizontal", "vertical"]
MOTIONS: tuple[Motion, ...] = ("hover", "yaw", "horizontal", "vertical")

TrackStatus = Literal["acquiring", "tracking", "coasting", "lost"]


@dataclass(frozen=True)
class BpfEstimate:
    """Blade-passing frequency content of one window.

    ``bpf_hz`` is the amplitude-weighted BPF over the fundamental and its harmonics
    (paper Sec. 4.1); ``peaks_hz`` holds one fundamental per distinct BPF family
    (one in hover/vertical motion, two or more in yaw/horizontal motion), lowest first.
    ``nan`` and an empty tuple when no drone tone is found.
    """

    bpf_hz: float
    peaks_hz: tuple[float, ...] = ()
    peak_levels_db: tuple[float, ...] = ()
    quality: float = 0.0

    @property
    def n_peaks(self) -> int:
        return len(self.peaks_hz)


@dataclass(frozen=True)
class DoaEstimate:
    """Direction of arrival in the array frame.

    ``unit_xyz`` points from the array centre to the source; ``azimuth_rad`` is
    counter-clockwise from the array x-axis, ``elevation_rad`` above the array plane
    (the paper's phi is pi/2 - elevation). ``quality`` is in [0, 1].
    """

    azimuth_rad: float
    elevation_rad: float
    quality: float
    sharpness: float = float("nan")   # GCC-PHAT peak-to-sidelobe figure, mean over pairs
    residual_s: float = float("nan")  # rms least-squares TDoA residual over pairs

    @property
    def unit_xyz(self) -> np.ndarray:
        ce = np.cos(self.elevation_rad)
        return np.array(
            [ce * np.cos(self.azimuth_rad), ce * np.sin(self.azimuth_rad), np.sin(self.elevation_rad)]
        )


@dataclass(frozen=True)
class EchoArrival:
    """One discrete echo of the drone's sound at an array, in one window.

    ``delay_s``: how long after the direct sound it arrives at the array centre;
    ``unit_xy``: the in-plane part of its arrival direction in the array frame (as
    ``DoaEstimate.unit_xyz[:2]``: shorter is higher up); ``rms_s``: the rms residual of
    the microphones' delays about that plane wave; ``strength``: the mean whitened
    autocorrelation peak over the microphones (``b / (1 + b^2)`` for an echo of amplitude b).
    """

    delay_s: float
    unit_xy: tuple[float, float]
    rms_s: float
    strength: float


@dataclass(frozen=True)
class Observation:
    """What one array heard in one window.

    ``t_s`` is the centre of the window on the recording clock (time of *hearing*;
    the tracker converts to emission time). ``flags`` names defects of the input
    ("nan", "silent", "clipped", "dc_offset", "dead_mic", "short") that lowered its quality.
    ``echoes``: candidate echoes of the window (``DoaConfig.echo_arrivals``), strongest
    slot first; most are not the ceiling's, and the tracker tells which is.
    """

    t_s: float
    array_id: str
    bpf: BpfEstimate | None
    doa: DoaEstimate | None
    level_db: float = float("nan")   # band level, dB SPL (pascal input) or dBFS
    snr_db: float = float("nan")
    flags: frozenset[str] = frozenset()
    echoes: tuple[EchoArrival, ...] = ()


@dataclass(frozen=True, eq=False)
class Estimate:
    """One tracker output in the site frame (ENU, metres).

    ``t_s`` is the *emission* time on the recording clock (hearing time - range / c).
    ``covariance`` is the 6x6 covariance of [x, y, z, vx, vy, vz]; ``quality`` in [0, 1].
    ``reset_counter`` increments whenever the estimate jumps (re-acquisition, a yaw
    hypothesis replaced) so that an autopilot EKF can reset instead of rejecting it.
    """

    t_s: float
    position_m: tuple[float, float, float]
    velocity_m_s: tuple[float, float, float]
    covariance: np.ndarray = field(repr=False)
    motion: Motion
    los: bool
    quality: float
    status: TrackStatus = "tracking"
    reset_counter: int = 0
    track_id: int = 1

    @property
    def sigma_m(self) -> tuple[float, float, float]:
        d = np.sqrt(np.clip(np.diag(self.covariance)[:3], 0.0, None))
        return (float(d[0]), float(d[1]), float(d[2]))
