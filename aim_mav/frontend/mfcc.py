"""Mel-frequency cepstral coefficients over the drone band (paper Sec. 4.2, Fig. 9).

The identifier (:mod:`aim_mav.identify`) feeds these to its LSTM, after DronePrint
(Kolamunna et al. 2021). Own numpy/scipy code, checked against librosa in
``tests/frontend/test_mfcc.py``; the formula is librosa's with the Slaney mel scale, so
the two agree to float precision on matched parameters.

For frame t (``win = round(frame_s * fs)`` samples, hop ``round(hop_s * fs)``)::

    X[k, t]   = sum_n w[n] x[t * hop + n] exp(-2 pi i k n / win)      (periodic Hann w)
    P[k, t]   = |X[k, t]|^2                                            (power spectrum)
    M[m, t]   = sum_k H[m, k] P[k, t]                                  (mel filterbank)
    L[m, t]   = 10 log10(max(M[m, t], amin))                           (dB, ref 1.0)
    C[q, t]   = sqrt(2/n_mels)' sum_m L[m, t] cos(pi q (2 m + 1) / (2 n_mels))
                                                                       (DCT-II, orthonormal)

``H`` are ``n_mels`` triangles on the Slaney mel scale (linear below 1 kHz at 200/3 Hz per
mel, logarithmic above with 27 mels per factor 6.4; Slaney 1998, Auditory Toolbox) with
edges from ``fmin_hz`` to ``fmax_hz``, each scaled to unit area (``2 / (f_{m+2} - f_m)``).
``sqrt(2/n_mels)'`` is the orthonormal DCT scale (``sqrt(1/n_mels)`` for q = 0).
With ``top_db`` the dB values are clipped to ``max(L) - top_db`` over the whole input,
as ``librosa.power_to_db`` does; the identifier leaves it off (``None``) so that a
window's features do not depend on what else is in the clip.

The default band, 50 Hz to 4 kHz, holds the BPF of every profile in params/drones
(about 130 Hz for a heavy octocopter to 700 Hz for a Crazyflie) and their first harmonics;
64 mels put a filter every ~35 Hz below 1 kHz, fine enough for the harmonic comb to show
in the higher cepstral coefficients.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft

__all__ = ["mfcc", "MfccPlan", "mel_filterbank", "hz_to_mel", "mel_to_hz", "frame_signal"]

_F_SP_HZ = 200.0 / 3.0          # Slaney: Hz per mel below the break
_MIN_LOG_HZ = 1000.0            # break between the linear and the log part
_MIN_LOG_MEL = _MIN_LOG_HZ / _F_SP_HZ
_LOGSTEP = np.log(6.4) / 27.0   # 27 mels per factor 6.4 above 1 kHz


def hz_to_mel(f_hz: np.ndarray | float) -> np.ndarray:
    """Slaney mel scale: f / (200/3) below 1 kHz, 15 + ln(f / 1000) / (ln(6.4) / 27) above."""
    f = np.asarray(f_hz, dtype=np.float64)
    lin = f / _F_SP_HZ
    log = _MIN_LOG_MEL + np.log(np.maximum(f, _MIN_LOG_HZ) / _MIN_LOG_HZ) / _LOGSTEP
    return np.where(f >= _MIN_LOG_HZ, log, lin)


def mel_to_hz(mel: np.ndarray | float) -> np.ndarray:
    """Inverse of :func:`hz_to_mel`."""
    m = np.asarray(mel, dtype=np.float64)
    lin = m * _F_SP_HZ
    log = _MIN_LOG_HZ * np.exp(_LOGSTEP * (np.maximum(m, _MIN_LOG_MEL) - _MIN_LOG_MEL))
    return np.where(m >= _MIN_LOG_MEL, log, lin)


def mel_filterbank(
    sample_rate_hz: float, n_fft: int, *, n_mels: int, fmin_hz: float, fmax_hz: float
) -> np.ndarray:
    """Slaney-normalised triangular mel filters [shape=(n_mels, n_fft // 2 + 1)].

    Triangle m rises from edge f_m to f_{m+1} and falls to f_{m+2}, the n_mels + 2 edges
    equally spaced in mel from ``fmin_hz`` to ``fmax_hz``; its height is 2 / (f_{m+2} - f_m)
    so every filter has unit area in Hz.
    """
    fft_hz = np.fft.rfftfreq(n_fft, d=1.0 / sample_rate_hz)
    edges_hz = mel_to_hz(np.linspace(hz_to_mel(fmin_hz), hz_to_mel(fmax_hz), n_mels + 2))
    fdiff = np.diff(edges_hz)
    ramps = edges_hz[:, None] - fft_hz[None, :]
    lower = -ramps[:-2] / fdiff[:-1, None]
    upper = ramps[2:] / fdiff[1:, None]
    weights = np.maximum(0.0, np.minimum(lower, upper))
    weights *= (2.0 / (edges_hz[2:] - edges_hz[:-2]))[:, None]
    return weights


def frame_signal(x: np.ndarray, win: int, hop: int) -> np.ndarray:
    """Frames of the last axis, fully inside the signal [shape=(..., n_frames, win)] (a view)."""
    n = x.shape[-1]
    if n < win:
        return np.zeros(x.shape[:-1] + (0, win), dtype=x.dtype)
    frames = np.lib.stride_tricks.sliding_window_view(x, win, axis=-1)
    return frames[..., ::hop, :]


def _periodic_hann(win: int) -> np.ndarray:
    """w[n] = 0.5 - 0.5 cos(2 pi n / win), n = 0 .. win-1 (scipy's get_window('hann'))."""
    return 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(win) / win)


@dataclass(frozen=True, eq=False)
class MfccPlan:
    """Precomputed window and filterbank for repeated :func:`mfcc` calls with fixed parameters.

    ``MfccPlan.create(sample_rate_hz, **params)(x)`` equals ``mfcc(x, sample_rate_hz, **params)``;
    the plan keeps only the FFT bins the filters touch (``band``), so the filterbank
    product is small (and stays off multi-threaded BLAS, which stalls on a busy machine).
    """

    sample_rate_hz: float
    n_mfcc: int
    win: int
    hop: int
    window: np.ndarray          # [shape=(win,)] periodic Hann
    filters_t: np.ndarray       # [shape=(n_band_bins, n_mels)] filterbank, transposed, band only
    band: slice                 # FFT bins with a non-zero weight
    amin: float
    top_db: float | None
    dtype: type = np.float64    # float32 halves memory and runs the FFT ~5x faster

    @classmethod
    def create(
        cls,
        sample_rate_hz: float,
        *,
        n_mfcc: int = 32,
        n_mels: int = 64,
        fmin_hz: float = 50.0,
        fmax_hz: float = 4000.0,
        frame_s: float = 0.05,
        hop_s: float = 0.025,
        amin: float = 1e-10,
        top_db: float | None = None,
        dtype: type = np.float64,
    ) -> MfccPlan:
        """Validate the parameters (see :func:`mfcc`) and precompute; ValueError when out of range.

        ``dtype`` (float64 or float32) is the arithmetic precision; float32 agrees with
        float64 to ~1e-4 of the coefficients' scale and is what the identifier runs.
        """
        if dtype not in (np.float64, np.float32):
            raise ValueError(f"{dtype=} must be numpy.float64 or numpy.float32")
        if not sample_rate_hz > 0:
            raise ValueError(f"{sample_rate_hz=} must be positive")
        if not 0.0 <= fmin_hz < fmax_hz <= sample_rate_hz / 2.0:
            raise ValueError(f"{fmin_hz=} and {fmax_hz=} must satisfy 0 <= fmin_hz < fmax_hz <= {sample_rate_hz / 2.0:g} (Nyquist)")
        if not 1 <= n_mfcc <= n_mels:
            raise ValueError(f"{n_mfcc=} must be between 1 and {n_mels=}")
        win = int(round(frame_s * sample_rate_hz))
        hop = int(round(hop_s * sample_rate_hz))
        if win < 2 or hop < 1:
            raise ValueError(f"{frame_s=} and {hop_s=} give {win} and {hop} samples at {sample_rate_hz:g} Hz; need >= 2 and >= 1")
        fb = mel_filterbank(sample_rate_hz, win, n_mels=n_mels, fmin_hz=fmin_hz, fmax_hz=fmax_hz)
        used = np.flatnonzero(fb.any(axis=0))
        band = slice(int(used[0]), int(used[-1]) + 1) if used.size else slice(0, 1)
        return cls(float(sample_rate_hz), int(n_mfcc), win, hop, _periodic_hann(win).astype(dtype),
                   np.ascontiguousarray(fb[:, band].T, dtype=dtype), band, float(amin), top_db, dtype)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """MFCC of mono ``x`` [shape=(n_samples,)] -> [shape=(n_mfcc, n_frames)]."""
        x = np.asarray(x, dtype=self.dtype)
        if x.ndim != 1:
            raise ValueError(f"x.shape={x.shape}: expected mono audio [shape=(n_samples,)]")
        frames = frame_signal(x, self.win, self.hop)              # (n_frames, win)
        if frames.shape[0] == 0:
            return np.zeros((self.n_mfcc, 0))
        spec = scipy.fft.rfft(frames * self.window, axis=-1, workers=1)[:, self.band]
        power = spec.real**2 + spec.imag**2                        # (n_frames, n_band_bins)
        mel = np.einsum("tk,km->tm", power, self.filters_t)       # no BLAS threads
        log_mel = 10.0 * np.log10(np.maximum(mel, self.dtype(self.amin)))
        if self.top_db is not None:
            log_mel = np.maximum(log_mel, log_mel.max() - self.top_db)
        return scipy.fft.dct(log_mel, type=2, norm="ortho", axis=-1, workers=1)[:, : self.n_mfcc].T.astype(np.float64)


def mfcc(
    x: np.ndarray,
    sample_rate_hz: float,
    *,
    n_mfcc: int = 32,
    n_mels: int = 64,
    fmin_hz: float = 50.0,
    fmax_hz: float = 4000.0,
    frame_s: float = 0.05,
    hop_s: float = 0.025,
    amin: float = 1e-10,
    top_db: float | None = None,
) -> np.ndarray:
    """MFCC of a mono signal (formula in the module docstring).

    Parameters
    ----------
    x : np.ndarray [shape=(n_samples,)]
        Mono audio (any consistent unit: full scale or pascal; the unit only shifts c0).
    sample_rate_hz : sampling rate of ``x``.
    n_mfcc : cepstral coefficients kept (c0 .. c_{n_mfcc-1}), at most ``n_mels``.
    n_mels : mel filters between ``fmin_hz`` and ``fmax_hz``.
    fmin_hz, fmax_hz : band edges; ``0 <= fmin_hz < fmax_hz <= sample_rate_hz / 2``.
    frame_s : frame (window and FFT) length in seconds; ``win = round(frame_s * fs)``.
    hop_s : hop between frame starts in seconds; ``hop = round(hop_s * fs)``.
    amin : power floor before the logarithm (silence gives ``10 log10(amin)`` dB).
    top_db : optional dynamic-range clip below the maximum, as librosa's ``power_to_db``.

    Returns
    -------
    np.ndarray [shape=(n_mfcc, n_frames)]
        ``n_frames = 1 + (n_samples - win) // hop`` (frames lie fully inside ``x``, no
        padding: librosa's ``center=False``); zero frames when ``x`` is shorter than a frame.

    Raises
    ------
    ValueError
        On parameters outside the ranges above or ``x`` not one-dimensional.

    For many calls with the same parameters, build an :class:`MfccPlan` once.
    """
    plan = MfccPlan.create(
        sample_rate_hz, n_mfcc=n_mfcc, n_mels=n_mels, fmin_hz=fmin_hz, fmax_hz=fmax_hz,
        frame_s=frame_s, hop_s=hop_s, amin=amin, top_db=top_db,
    )
    return plan(x)
