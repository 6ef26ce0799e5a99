"""Physics check of an identification: can the named drone make this clip's rotor tone?

A drone in flight holds its weight: over a clip of T seconds its mean thrust vector is
m (g z + dv / T) (dv: its velocity change over the clip; drag at indoor speeds adds well
under 1 %). Thrust goes with the square of the BPF (T_i = (k_T / n^2) F_i^2,
aim_mav.config), so with a = dv_max / (g T) the clip's BPF F of a drone of hover BPF F_h
lies in its flight band

    F_h sqrt(1 - a) (1 - tol)  <=  F  <=  F_h ((1 + a)^2 + a^2)^(1/4) (1 + tol)

(dv_max: the largest speed change over a clip, 2 x 1.5 m/s indoors; ``tol``: mass, air
density and the measurement's own error), and inside the profile's ``bpf_range_hz``. Over
a 3 s clip that is F_h x [0.92, 1.08]: a 7-inch quad at 288 Hz is not a Mini 2 (hover
328 Hz) nor a Phantom 4 (193 Hz); over 1 s it is F_h x [0.81, 1.17], and short clips say
little.

Measurement: the mean power spectrum of short segments spread over the clip (Welch), its
peaks (aim_mav.frontend.bpf.find_peaks) and the harmonic salience S(f0) = sum_k z_k of
candidates f0 = f_peak / k in the profile's ``bpf_range_hz`` (as the front end scores a
BPF, aim_mav.frontend.bpf). The check passes when the best comb inside the flight band
scores at least ``min_strength`` of the best in the whole ``bpf_range_hz``: the drone's
own comb is then (nearly) the strongest tone it could be, even beside a loud interferer
line (a 600 Hz tone over a quiet Crazyflie); another drone's comb outside the flight band
leaves only partial aliases inside it (the 288 Hz comb puts one harmonic on a 345.6 Hz
candidate, 6/5 of it). No shaft-line comb here (the front end's blade-count term): its
lines at F / n put a comb at 2/3 F on F's harmonics, the alias this check must refuse.
No rotor tone in the flight band fails the check too: the named drone would be heard.

Limits: a drone whose BPF is within the flight band of a profile passes (the network must
tell them apart), and so do octave aliases: a 288 Hz comb puts its 1st-4th harmonics on a
144 Hz comb (a Y6's band) and its even ones on a 576 Hz comb (a 5-inch's), which the
salience scores at well over half of the true comb's. Short clips have wide flight bands.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.fft as sfft

from aim_mav.frontend.bpf import BpfConfig, find_peaks, fundamental_candidates, harmonic_salience

__all__ = ["BpfCheck", "ClipBpf", "clip_bpf", "G_M_S2"]

G_M_S2 = 9.80665


@lru_cache(maxsize=8)
def _hann32(n: int) -> np.ndarray:
    w = np.hanning(n + 2)[1:-1].astype(np.float32)
    w.flags.writeable = False
    return w


def _mean_power(x: np.ndarray, fs: float, segment_s: float, max_segments: int) -> tuple[np.ndarray, float, int]:
    """Mean Hann power spectrum of up to ``max_segments`` non-overlapping segments spread
    evenly over the clip (float32 FFT): (P, bin_hz, segment length in samples)."""
    n = min(int(round(segment_s * fs)), len(x))
    n_seg = max(1, min(max_segments, len(x) // n))
    starts = np.linspace(0, len(x) - n, n_seg).astype(int)
    segs = np.lib.stride_tricks.sliding_window_view(np.asarray(x, np.float32), n)[starts]
    segs = segs - segs.mean(axis=1, keepdims=True)
    spec = sfft.rfft(segs * _hann32(n), axis=-1, workers=1)
    p = (spec.real**2 + spec.imag**2).mean(axis=0, dtype=np.float64)
    return p, fs / n, n


@dataclass(frozen=True)
class ClipBpf:
    """The rotor comb of a clip as seen for one profile: ``bpf_hz``, the strongest comb
    inside the flight band (nan: none), and ``strength``, its salience over the strongest
    comb's in the profile's whole ``bpf_range_hz`` (1: the flight band holds the strongest)."""

    bpf_hz: float
    strength: float


def clip_bpf(x: np.ndarray, fs: float, *, search_hz: tuple[float, float], flight_hz: tuple[float, float],
             segment_s: float = 0.2, max_segments: int = 6, config: BpfConfig = BpfConfig()) -> ClipBpf:
    """The rotor comb of a mono clip in ``flight_hz`` against the strongest in ``search_hz``.

    Spectrum: the mean of the Hann power spectra of up to ``max_segments`` segments of
    ``segment_s`` spread evenly over the clip (a bounded cost per clip; 0.2 s, 5 Hz bins:
    0.1 s segments blurred the low combs, 133-150 Hz, of the heavy frames on renders).
    Candidates f0 = f_peak / k (k = 1..n_harmonics) in ``search_hz``, scored by their
    harmonic salience (module docstring).
    """
    p, bin_hz, n = _mean_power(x, fs, segment_s, max_segments)
    lo, hi = search_hz
    nh = config.n_harmonics
    top = min(config.max_freq_hz, 0.45 * fs, (nh + 0.5) * hi)
    peaks = find_peaks(p, bin_hz, n, lo_hz=0.45 * lo, hi_hz=top, snr_db=config.peak_snr_db)
    cands = fundamental_candidates(peaks.freq_hz, search_hz, nh)
    if len(cands) == 0:
        return ClipBpf(float("nan"), 0.0)
    score = harmonic_salience(peaks, cands, nh, config.max_freq_hz)
    inside = (cands >= flight_hz[0]) & (cands <= flight_hz[1])
    best = float(score.max())
    if not inside.any() or best <= 0:
        return ClipBpf(float("nan"), 0.0)
    j = int(np.flatnonzero(inside)[np.argmax(score[inside])])
    return ClipBpf(float(cands[j]), float(score[j] / best))


@dataclass(frozen=True)
class BpfCheck:
    """What one class's clip BPF must satisfy (from its drone profile; module docstring).

    ``hover_bpf_hz`` and ``bpf_range_hz`` are the profile's; ``max_dv_m_s``
    bounds the drone's speed change over a clip, ``tolerance`` is relative;
    ``min_strength``: the flight band's comb must score at least this share of the
    strongest comb in ``bpf_range_hz``.
    """

    hover_bpf_hz: float
    bpf_range_hz: tuple[float, float]
    max_dv_m_s: float = 3.0
    tolerance: float = 0.03
    min_strength: float = 0.5

    @classmethod
    def from_profile(cls, profile: Any, **options: float) -> BpfCheck:
        return cls(float(profile.hover_bpf_hz), (float(profile.bpf_range_hz[0]), float(profile.bpf_range_hz[1])),
                   **options)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> BpfCheck:
        c = cls(float(d["hover_bpf_hz"]), (float(d["bpf_range_hz"][0]), float(d["bpf_range_hz"][1])),
                float(d["max_dv_m_s"]), float(d["tolerance"]), float(d["min_strength"]))
        lo, hi = c.bpf_range_hz
        if not (0 < lo < c.hover_bpf_hz < hi and c.max_dv_m_s >= 0 and 0 <= c.tolerance < 1
                and 0 < c.min_strength <= 1):
            raise ValueError(f"BPF check {d} out of range")
        return c

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["bpf_range_hz"] = list(self.bpf_range_hz)
        return d

    def accepted_hz(self, duration_s: float) -> tuple[float, float]:
        """The BPF band a clip of ``duration_s`` seconds of this drone in flight can have."""
        a = self.max_dv_m_s / (G_M_S2 * max(duration_s, 1e-3))
        lo = self.hover_bpf_hz * math.sqrt(max(0.0, 1.0 - a)) * (1.0 - self.tolerance)
        hi = self.hover_bpf_hz * ((1.0 + a) ** 2 + a**2) ** 0.25 * (1.0 + self.tolerance)
        return max(lo, self.bpf_range_hz[0]), min(hi, self.bpf_range_hz[1])

    def measure(self, x: np.ndarray, fs: float) -> ClipBpf:
        """The clip's rotor comb in this drone's flight band over the clip (:func:`clip_bpf`)."""
        return clip_bpf(x, fs, search_hz=self.bpf_range_hz, flight_hz=self.accepted_hz(len(x) / fs))

    def passes(self, measured: ClipBpf) -> bool:
        """True when the drone can make the clip's tone: its comb in the flight band is
        (nearly) the strongest in the profile's band."""
        return bool(math.isfinite(measured.bpf_hz) and measured.strength >= self.min_strength)
