"""The front end: one array's frames in, :class:`~aim_mav.records.Observation` out.

Per 50 ms window (DESIGN.md "Front end"): input checks (non-finite samples, silence,
clipping, DC offset, dead microphones), GCC-PHAT DoA over the live pairs
(:mod:`aim_mav.frontend.doa`), BPF families from a reference microphone with track
continuity (:mod:`aim_mav.frontend.bpf`), and the band level and SNR
(:mod:`aim_mav.frontend.level`) over the BPF frequency window.

Latency: the DoA uses the window itself (its centre is ``window_s / 2`` behind the
newest sample, 25 ms at 50 ms). The BPF uses a longer frequency window, by default the
last 0.1 s (``BpfConfig.window_s``): its centre lags the newest sample by 50 ms, so the
BPF, level and SNR of an observation describe the rotors ``(0.1 - 0.05) / 2 = 25 ms``
earlier than its DoA, and a BPF step shows fully only after 0.1 s. That is what splits
two BPF families 15 Hz apart at 10 dB SNR (>= 95 % of windows, against 25-75 % with a
50 ms frequency window; tools/bench_frontend.py). The tracker may treat the BPF as
stamped ``t_s - 0.025``.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from aim_mav.config import ArrayGeometry, DroneProfile
from aim_mav.errors import AudioFormatError
from aim_mav.frontend.bpf import BpfAnalyzer, BpfConfig
from aim_mav.frontend.doa import DoaConfig, DoaEstimator
from aim_mav.frontend.frames import frame_length, iter_frames
from aim_mav.frontend.level import InputCheck, check_input, band_level_db, snr_db
from aim_mav.records import BpfEstimate, DoaEstimate, EchoArrival, Observation

__all__ = ["FrontEndConfig", "FrontEnd", "observe"]


@dataclass(frozen=True)
class FrontEndConfig:
    """Options of the whole front end; see :class:`DoaConfig` and :class:`BpfConfig`.

    ``dead_mic_db``: a microphone this far below the median channel level is dead.
    ``silence_dbfs`` / ``silence_db_spl``: below this level (every channel) the window is
    silent: no DoA, no BPF. ``clip_fraction``: share of samples at the channel's peak
    magnitude above which a channel counts as clipped.
    """

    window_s: float = 0.05
    doa: DoaConfig = field(default_factory=DoaConfig)
    bpf: BpfConfig = field(default_factory=BpfConfig)
    dead_mic_db: float = -40.0
    silence_dbfs: float = -110.0
    silence_db_spl: float = -10.0
    clip_fraction: float = 0.002


class FrontEnd:
    """Front end of one array. ``process(t_s, frame)`` per window, in time order.

    ``frame`` [shape=(n_mics, n_samples)] in ``units`` (``"pascal"``: level_db is dB SPL;
    ``"full_scale"``: dBFS, 0 dBFS = rms 1.0). A frame shorter than ``config.window_s``
    is zero-padded and flagged ``"short"``. Internal history: the BPF frequency window
    and the previous BPF (continuity); :meth:`reset` forgets both.
    """

    def __init__(
        self,
        geometry: ArrayGeometry,
        *,
        sample_rate_hz: float,
        speed_of_sound_m_s: float,
        drone: DroneProfile | None = None,
        array_id: str = "a1",
        config: FrontEndConfig = FrontEndConfig(),
        units: Literal["pascal", "full_scale"] = "full_scale",
    ) -> None:
        if units not in ("pascal", "full_scale"):
            raise AudioFormatError(f"units={units!r}; expected 'pascal' or 'full_scale'")
        self.geometry = geometry
        self.fs = float(sample_rate_hz)
        self.c = float(speed_of_sound_m_s)
        self.drone = drone
        self.array_id = array_id
        self.config = config
        self.units = units
        self.n_window = frame_length(config.window_s, self.fs)
        self.doa = DoaEstimator(
            geometry, sample_rate_hz=self.fs, speed_of_sound_m_s=self.c, n_samples=self.n_window, config=config.doa
        )
        search = drone.bpf_range_hz if drone is not None else None
        bcfg = config.bpf
        self.bpf = BpfAnalyzer(self.fs, search_hz=search, n_blades=drone.n_blades if drone else None, config=bcfg)
        self.p_ref = 20e-6 if units == "pascal" else 1.0
        self.silence_db = config.silence_db_spl if units == "pascal" else config.silence_dbfs

    def reset(self) -> None:
        self.bpf.reset()

    def process(self, t_s: float, frame: np.ndarray) -> Observation:
        x = np.asarray(frame)
        if x.dtype not in (np.float32, np.float64):  # (float32 capture stays float32: the stages compute in it)
            x = x.astype(float)
        if x.ndim == 1 and self.geometry.n_mics == 1:
            x = x[None, :]
        if x.ndim != 2 or x.shape[0] != self.geometry.n_mics:
            raise AudioFormatError(
                f"frame shape {np.shape(frame)}; {self.geometry.name} needs ({self.geometry.n_mics}, n_samples)"
            )
        chk: InputCheck = check_input(
            x, n_window=self.n_window, p_ref=self.p_ref, silence_db=self.silence_db,
            dead_mic_db=self.config.dead_mic_db, clip_fraction=self.config.clip_fraction,
        )
        flags = chk.flags
        x = chk.audio
        if "silent" in flags:
            self.bpf.update(np.zeros(x.shape[1]))
            level = band_level_db(x[chk.reference], self.fs, p_ref=self.p_ref)
            return Observation(t_s, self.array_id, None, None, level_db=level, snr_db=float("nan"), flags=flags)
        doa: DoaEstimate | None = None
        echoes: tuple[EchoArrival, ...] = ()
        if chk.live.sum() >= 3:
            bpf_hz = self.bpf.previous_hz
            doa = self.doa.estimate(self.doa.spectra(x, dc_free=True, bpf_hz=bpf_hz), live=chk.live)
            if doa is not None:
                echoes = self.doa.echo_arrivals(doa, live=chk.live, bpf_hz=bpf_hz)
        bpf: BpfEstimate = self.bpf.update(x[chk.reference])
        # level over the BPF frequency window (its spectrum is already there)
        level = band_level_db(None, self.fs, p_ref=self.p_ref, power=self.bpf.last_power, n_samples=self.bpf.last_n,
                              window=self.bpf._window)
        snr = snr_db(self.bpf.last_peaks, bpf, self.bpf.last_band)
        penalty = 1.0
        for f, k in (("nan", 0.5), ("clipped", 0.5), ("short", 0.5), ("dead_mic", 0.8)):
            if f in flags:
                penalty *= k
        if doa is not None and penalty < 1.0:
            doa = DoaEstimate(doa.azimuth_rad, doa.elevation_rad, doa.quality * penalty, doa.sharpness, doa.residual_s)
        if penalty < 1.0 and np.isfinite(bpf.bpf_hz):
            bpf = BpfEstimate(bpf.bpf_hz, bpf.peaks_hz, bpf.peak_levels_db, bpf.quality * penalty)
        return Observation(t_s, self.array_id, bpf, doa, level_db=level, snr_db=snr, flags=flags, echoes=echoes)


def observe(
    recording,  # aim_mav.audio.Recording
    *,
    window_s: float = 0.05,
    hop_s: float = 0.05,
    drone: DroneProfile | None = None,
    config: FrontEndConfig | None = None,
    array_ids: list[str] | None = None,
) -> Iterator[tuple[float, list[Observation]]]:
    """Run one :class:`FrontEnd` per array of a recording: ``(t_s, [Observation per array])``.

    ``drone`` defaults to the manifest's profile. Audio shorter than one window is an
    :class:`AudioFormatError` (from :func:`iter_frames`).
    """
    m = recording.manifest
    cfg = config or FrontEndConfig()
    if cfg.window_s != window_s:
        cfg = FrontEndConfig(window_s=window_s, doa=cfg.doa, bpf=cfg.bpf, dead_mic_db=cfg.dead_mic_db,
                             silence_dbfs=cfg.silence_dbfs, silence_db_spl=cfg.silence_db_spl, clip_fraction=cfg.clip_fraction)
    drone = drone if drone is not None else m.drone
    arrays = [a for a in m.arrays if array_ids is None or a.id in array_ids]
    if array_ids is not None:
        for want in array_ids:
            m.array(want)  # raises ConfigError naming the arrays there are
    fronts = [
        FrontEnd(a.placement.geometry, sample_rate_hz=m.sample_rate_hz, speed_of_sound_m_s=m.speed_of_sound_m_s,
                 drone=drone, array_id=a.id, config=cfg, units=m.units)
        for a in arrays
    ]
    audio = [recording.read_array(a.id, dtype=np.float32) for a in arrays]  # (what the stages compute in)
    iters = [iter_frames(x, m.sample_rate_hz, window_s=window_s, hop_s=hop_s) for x in audio]
    for frames in zip(*iters):
        t_s = frames[0][0]
        yield t_s, [fe.process(t, fr) for fe, (t, fr) in zip(fronts, frames)]
