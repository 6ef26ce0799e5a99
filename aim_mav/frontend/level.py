"""Input checks, band level and SNR of a window.

Level: ``L = 10 log10(mean(x_band^2) / p_ref^2)`` over ``band_hz`` (default 50 Hz to
8 kHz, the drone band), ``p_ref`` = 20 uPa for pascal input (dB SPL) or 1.0 for full
scale (dBFS, 0 dBFS = rms 1.0, so a full-scale sine is -3 dBFS). Computed from the Hann-
windowed spectrum by Parseval: ``mean(x^2) ~= 2 sum_band |X_k|^2 / (n_fft sum w^2)``.

SNR: tonal power of the BPF family's matched harmonic peaks (each a Hann main lobe of
1.5 bins equivalent noise bandwidth of the unpadded window) over the noise-floor power
in the BPF analysis band (0.45 x the lowest searched BPF up to (n_harmonics + 0.5) x the
highest, capped at 8 kHz), in dB; ``nan`` when no tone was found.

Input checks (defined behaviour for bad input, each a flag on the Observation):
``"nan"`` non-finite samples are replaced by 0 (a channel more than half non-finite is
dead); ``"dc_offset"`` a channel mean above half its rms (the mean is removed);
``"clipped"`` more than ``clip_fraction`` of a channel's samples sit at its peak magnitude;
``"dead_mic"`` a channel ``dead_mic_db`` below the median channel (or constant) is left out
of the DoA pairs and the BPF reference; ``"silent"`` every channel below the silence level:
no DoA and no BPF; ``"short"`` fewer samples than a window: zero-padded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft

from aim_mav.records import BpfEstimate

__all__ = ["InputCheck", "check_input", "band_level_db", "snr_db"]


@dataclass(frozen=True)
class InputCheck:
    audio: np.ndarray          # cleaned, DC-free, padded [shape=(n_mics, n_window)]
    live: np.ndarray           # bool per microphone
    reference: int             # the live microphone the BPF listens to
    flags: frozenset[str]


def check_input(
    x: np.ndarray, *, n_window: int, p_ref: float, silence_db: float, dead_mic_db: float, clip_fraction: float
) -> InputCheck:
    """Clean one frame and name its defects (see the module docstring).

    The per-microphone decisions work on Python floats: a numpy call on a 6-element array
    costs more than the arithmetic (1-9 us each), and this runs every window.
    """
    flags: set[str] = set()
    n_mics, n = x.shape
    if n == 0:
        flags.update(("short", "silent"))
        return InputCheck(np.zeros((n_mics, n_window)), np.zeros(n_mics, bool), 0, frozenset(flags))
    bad_ch = [False] * n_mics
    total = x.sum(axis=1, keepdims=True, dtype=np.float64)
    if not np.isfinite(total).all():  # one pass: any NaN/inf makes its channel's sum non-finite
        finite = np.isfinite(x)
        if not finite.all():  # (not just a sum that overflowed)
            flags.add("nan")
            bad_ch = (finite.mean(axis=1) < 0.5).tolist()
            x = np.where(finite, x, 0.0)
            total = x.sum(axis=1, keepdims=True, dtype=np.float64)
    mean = total / n
    # the rest on the DC-free float32 copy every later stage reads (half the memory traffic;
    # the mean is taken and removed in float64 before the cast, so a large DC offset costs
    # nothing, and a float32 frame gives the same copy as its float64 twin)
    xc = np.empty((n_mics, max(n, n_window)), np.float32)
    np.subtract(x, mean, out=xc[:, :n], casting="same_kind")
    xc[:, n:] = 0.0
    xn = xc[:, :n]
    if n < n_window:
        flags.add("short")
    rms = [math.sqrt(v / n) for v in np.einsum("ij,ij->i", xn, xn).tolist()]
    means = mean[:, 0].tolist()
    if any(abs(m) > 0.5 * r + 1e-12 * p_ref for m, r in zip(means, rms)):
        flags.add("dc_offset")
    # clipping: the share of raw samples x = xc + mean within 0.1 % of the channel's peak |x|
    m32 = mean.astype(np.float32)
    peak = np.maximum(xn.max(axis=1) + m32[:, 0], -(xn.min(axis=1) + m32[:, 0]))
    at_peak = np.count_nonzero(np.abs(xn + m32) >= 0.999 * peak[:, None], axis=1).tolist()
    if any(pk > 0 and k > clip_fraction * n and r > 0 for pk, k, r in zip(peak.tolist(), at_peak, rms)):
        flags.add("clipped")
    level = [20 * math.log10(max(r, 1e-300) / p_ref) for r in rms]
    silent = [v < silence_db for v in level]
    if all(silent):
        flags.add("silent")
        return InputCheck(xc, np.zeros(n_mics, bool), 0, frozenset(flags))
    alive = sorted(v for v, s in zip(level, silent) if not s)
    med = 0.5 * (alive[(len(alive) - 1) // 2] + alive[len(alive) // 2])
    live = [not (bad or s or v < med + dead_mic_db or r == 0) for bad, s, v, r in zip(bad_ch, silent, level, rms)]
    if not all(live) and n_mics > 1:
        flags.add("dead_mic")
    ref = live.index(True) if any(live) else 0
    return InputCheck(xc, np.array(live), ref, frozenset(flags))


def band_level_db(
    x: np.ndarray | None,
    sample_rate_hz: float,
    *,
    p_ref: float,
    band_hz: tuple[float, float] = (50.0, 8000.0),
    power: np.ndarray | None = None,
    n_samples: int = 0,
    window: np.ndarray | None = None,
) -> float:
    """Band level of one channel in dB re ``p_ref`` (Parseval on the Hann spectrum).

    Either the samples ``x`` or an already computed Hann power spectrum ``power`` of
    ``n_samples`` samples (any zero padding) may be given.
    """
    if power is None:
        n = len(x)
        w = np.hanning(n + 2)[1:-1]
        n_fft = sfft.next_fast_len(n, real=True)
        p = np.abs(sfft.rfft(x * w, n_fft)) ** 2
    else:
        n = n_samples
        w = window if window is not None and len(window) == n else np.hanning(n + 2)[1:-1]
        p = power
        n_fft = 2 * (len(p) - 1)
    # bins k with band_hz[0] <= k fs / n_fft <= band_hz[1]: a slice
    lo = max(0, int(np.ceil(band_hz[0] * n_fft / sample_rate_hz - 1e-9)))
    hi = min(len(p) - 1, int(np.floor(band_hz[1] * n_fft / sample_rate_hz + 1e-9)))
    power = 2.0 * p[lo : hi + 1].sum() / (n_fft * float(np.dot(w, w)))
    return float(10 * np.log10(max(power, 1e-300) / p_ref**2))


def snr_db(peaks, bpf: BpfEstimate, band: tuple[int, int] | None) -> float:
    """Tonal-to-noise ratio in dB of the matched BPF harmonics (``nan`` without a tone)."""
    if peaks is None or band is None or not np.isfinite(bpf.bpf_hz) or len(peaks.freq_hz) == 0:
        return float("nan")
    f0 = bpf.bpf_hz
    k = np.round(peaks.freq_hz / f0)
    near = (k >= 1) & (np.abs(peaks.freq_hz - k * f0) <= np.maximum(peaks.lobe_hz, 0.03 * k * f0))
    if not near.any():
        return float("nan")
    enbw_bins = 1.5 * peaks.lobe_hz / 2.0 / peaks.bin_hz
    tonal = peaks.power[near].sum() * enbw_bins
    lo, hi = band
    noise = peaks.floor[lo:hi].sum()
    return float(10 * np.log10(max(tonal, 1e-300) / max(noise, 1e-300)))
