"""Direction of arrival: GCC-PHAT per microphone pair, least squares over all pairs.

Conventions (DESIGN.md "Directions"): ``u`` is the unit vector from the array centre to
the source in the array frame; the array is planar (all mics at one z), so only its
in-plane part ``v = u_xy`` is observed, ``|v| = cos(elevation)``, and the up/down
ambiguity is resolved toward the array's open side (+z). Far field: a plane wave from
``u`` reaches microphone m at ``t_m = -p_m . u / c`` (plus a common delay), so the time
difference of arrival of pair (i, j) is

    tau_ij = t_i - t_j = -(p_i - p_j) . u / c.                                   (TDoA)

GCC-PHAT (Knapp & Carter 1976, "The generalized correlation method for estimation of
time delay", IEEE TASSP 24(4)): with X_m the windowed spectrum of mic m,

    R_ij(tau) = sum_f W_ij(f) Re[ C_ij(f) / |C_ij(f)| exp(j 2 pi f tau) ],  C_ij = X_i X_j^*

peaks at tau = tau_ij. ``W_ij`` keeps the drone band ``band_hz`` and, for the per-pair
peak search, only bins below the pair's spatial-aliasing limit ``c / (2 d_ij)`` (the
9.26 cm diagonals of the 6-mic ring alias above ~1.85 kHz). The integer peak is refined
by a parabola through its neighbours (sub-sample).

Direction: least squares over all pairs of ``D v = -c tau`` with ``D`` the rows
``(p_i - p_j)_xy`` (weighted by each pair's normalised peak height). The paper's eq. 2
(square 4-mic array, diagonal d) is the special case of the two diagonal pairs:
``tan(alpha) = tau_42 / tau_31``, ``sin(phi) = (c/d) sqrt(tau_42^2 + tau_31^2)``
(:func:`doa_eq2`; tested equal to :func:`ls_doa`).

SRP-PHAT refinement (on by default; it earns its cost, tools/bench_doa.py: a 5-10x
smaller per-frame error than least squares alone, 0.1-0.5 deg instead of 1-5 deg): the
steered response power of all pairs over the 1-12 kHz band, ``J(v) = sum_ij
R_ij(tau_ij(v))``, starts from the best point of a coarse grid over the in-plane
direction (``|v| <= 1``, step 0.08, the GCC tables read by linear interpolation;
``DoaConfig.ls_start`` adds the least-squares answer as a candidate: on the
tools/bench_doa.py frames it was the better start in 42 % of frames but moved no frame's
answer by 0.01 deg, for a quarter of the DoA's time), then is maximised by Newton steps in
``v`` with exact derivatives of the continuous GCC (no fine grid, no interpolation bias;
a last step shorter than ~0.1 deg is taken on the quadratic model without evaluating J
again). Above the per-pair aliasing limits the joint response still has one peak near
the start, so the higher harmonics and the rotor broadband sharpen the direction, and a
reflection that misleads a few pairs' peaks does not move the joint maximum much.

Echo cancellation (on by default, :class:`EchoCanceller`): before the spectra, the two
strongest discrete echoes 2-12 ms after the direct sound (a ceiling above a low drone, a
near wall) are removed from each microphone by a one-tap delayed linear prediction.
A ceiling image lifts a low drone's elevation (the ``b^2`` image term of GCC-PHAT pulls
the SRP maximum toward it): on the 18 m hall render (tools/doa_bias.py) the signed median
elevation error at true elevation < 8 deg drops from +2.5 to +1.4 deg, 8-12 deg from +1.8
to +1.2, 12-20 deg from +1.2 to +0.7, at ~0.4 ms per window. The searched delays end at
12 ms (a 5 m ceiling over a drone more than ~5 m away; nearer, the drone is high in the
array's view, where the image biases little: +0.3 deg at 20-40 deg, with or without);
16 ms measured no better and costs more.

Quality: ``sharpness`` is the normalised steered response at the answer (1: every pair
and bin in phase; ~0 for unrelated noise), ``residual_s`` the rms distance from each
pair's fitted TDoA to its own nearest GCC peak; ``quality = sqrt(sharpness) *
exp(-(residual / 0.25 sample)^2)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.fft as sfft
import scipy.sparse
from scipy.ndimage import uniform_filter1d

from aim_mav.config import ArrayGeometry
from aim_mav.errors import AudioFormatError, ConfigError
from aim_mav.records import DoaEstimate, EchoArrival

__all__ = [
    "DoaConfig",
    "DoaEstimator",
    "array_pairs",
    "gcc_phat",
    "ls_doa",
    "doa_eq2",
    "tdoa_from_direction",
    "EchoCanceller",
]


@dataclass(frozen=True)
class DoaConfig:
    """Options of the DoA stage.

    ``method``: ``"ls"`` is the per-pair peaks + least squares alone (the classic GCC-PHAT
    front end); ``"srp"`` (default) starts from the best point of a coarse steered-response
    grid over the in-plane direction (``grid_step`` in units of |v|), which is robust to
    the few pairs a strong reflection misleads, and ``ls_start`` also tries the
    least-squares answer (off by default: it changed no direction on the benchmark
    frames and costs the per-pair peak search).
    ``band_hz``: bins used: the upper drone harmonics and the rotor broadband (pink to
    >= 12 kHz). Below ~1 kHz a 9 cm array sees little phase (tones below ~400 Hz carry
    almost no direction) and rooms reverberate most; on simulated rooms (RT60 0.6 s) the
    1-12 kHz band cut the per-frame error about eightfold against 0.4-6 kHz.
    ``coarse_min_hz``, ``coarse_max_hz``: the per-pair peak-search band (further capped
    at each pair's aliasing limit), used for the least-squares start. ``refine``:
    joint SRP-PHAT Newton refinement. ``phat_beta``: 1 is PHAT; below 1 keeps some of
    the magnitude so that strong drone bins count more (PHAT-beta). ``bin_stride``: use
    every n-th bin of the Hann spectrum (neighbouring bins of a Hann window are strongly
    correlated, so 2 costs little accuracy and halves the work; the lag period
    n_fft / stride stays far above the +-13-sample delays).
    ``echo_cancel``: how many discrete echoes per microphone :class:`EchoCanceller`
    removes before the spectra (0: off); ``echo_lag_s``: the echo delays searched (after
    the direct sound); ``echo_smooth_bins``: the spectral-envelope width of its whitening;
    ``echo_skip_bpf``: leave the rotors' period out of the echo search (see
    :class:`EchoCanceller`). ``echo_arrivals``: how many echo delays per window
    :meth:`DoaEstimator.echo_arrivals` measures (0: none; needs ``echo_cancel``), searched
    to ``echo_arrival_lag_s``.
    """

    band_hz: tuple[float, float] = (1000.0, 12000.0)
    coarse_min_hz: float = 400.0
    coarse_max_hz: float = 6000.0
    method: Literal["srp", "ls"] = "srp"
    grid_step: float = 0.08
    refine: bool = True
    refine_iterations: int = 3
    phat_beta: float = 1.0
    fft_oversample: int = 1
    bin_stride: int = 2
    ls_start: bool = False
    echo_cancel: int = 2
    echo_lag_s: tuple[float, float] = (0.002, 0.012)
    echo_smooth_bins: int = 31
    echo_skip_bpf: bool = False
    echo_arrivals: int = 2
    echo_arrival_lag_s: float = 0.020


def array_pairs(n_mics: int) -> np.ndarray:
    """All microphone pairs (i, j), i < j [shape=(n_pairs, 2)]."""
    i, j = np.triu_indices(n_mics, k=1)
    return np.stack([i, j], axis=1)


def tdoa_from_direction(mics_m: np.ndarray, pairs: np.ndarray, unit_xyz: np.ndarray, speed_of_sound_m_s: float) -> np.ndarray:
    """Far-field TDoA ``tau_ij = -(p_i - p_j) . u / c`` in seconds [shape=(n_pairs,)]."""
    d = mics_m[pairs[:, 0]] - mics_m[pairs[:, 1]]
    return -(d @ np.asarray(unit_xyz, dtype=float)) / speed_of_sound_m_s


def _check_planar(geometry: ArrayGeometry) -> None:
    if not geometry.is_planar:
        raise ConfigError(
            f"geometry {geometry.name}: microphones span {np.ptp(geometry.mics_m[:, 2]) * 1e3:.1f} mm in z; "
            "the DoA stage needs a planar array (all mics at one z in the array frame)"
        )


def ls_doa(
    pair_diff_m: np.ndarray,
    tdoa_s: np.ndarray,
    speed_of_sound_m_s: float,
    *,
    weights: np.ndarray | None = None,
) -> tuple[float, float, np.ndarray]:
    """Least-squares far-field direction from pair TDoAs of a planar array.

    Solves ``min_v sum_p w_p (d_p . v + c tau_p)^2`` over the in-plane direction
    ``v`` (``d_p = (p_i - p_j)_xy``, metres [shape=(n_pairs, 2 or 3)]). Returns
    ``(azimuth_rad, elevation_rad, v)``: azimuth = atan2(v_y, v_x), elevation =
    arccos(min(|v|, 1)) on the +z side. Needs pairs spanning the plane (rank 2).
    """
    d = np.asarray(pair_diff_m, dtype=float)[:, :2]
    b = -speed_of_sound_m_s * np.asarray(tdoa_s, dtype=float)
    w = np.ones(len(b)) if weights is None else np.asarray(weights, dtype=float)
    dw = d * w[:, None]
    a = dw.T @ d
    rhs = dw.T @ b
    det = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
    if not det > 1e-8 * (a[0, 0] + a[1, 1]) ** 2:
        raise AudioFormatError("the microphone pairs left do not span the array plane; no direction")
    v = np.array([a[1, 1] * rhs[0] - a[0, 1] * rhs[1], a[0, 0] * rhs[1] - a[1, 0] * rhs[0]]) / det
    return _angles(v) + (v,)


def _spans_plane(pair_diff_m: np.ndarray) -> bool:
    """Whether the pairs' in-plane baselines span the plane (rank 2)."""
    a = pair_diff_m[:, :2].T @ pair_diff_m[:, :2]
    return bool(a[0, 0] * a[1, 1] - a[0, 1] ** 2 > 1e-8 * (a[0, 0] + a[1, 1]) ** 2)


def _angles(v: np.ndarray) -> tuple[float, float]:
    x, y = float(v[0]), float(v[1])
    return math.atan2(y, x), math.acos(min(math.hypot(x, y), 1.0))


def doa_eq2(tau_31_s: float, tau_42_s: float, *, diagonal_m: float, speed_of_sound_m_s: float) -> tuple[float, float]:
    """The paper's eq. 2 for a square 4-mic array: ``(azimuth_rad, elevation_rad)``.

    ``tan(alpha) = tau_42 / tau_31``, ``sin(phi) = (c/d) sqrt(tau_42^2 + tau_31^2)``,
    elevation = pi/2 - phi. With tau_ij = t_i - t_j (arrival-time difference, the
    convention of this module) and M1..M4 on the -x, -y, +x, +y axes (ReSpeaker 4-mic
    order), the quadrant is that of (-tau_31, -tau_42).
    """
    az = float(np.arctan2(-tau_42_s, -tau_31_s))
    s = speed_of_sound_m_s / diagonal_m * float(np.hypot(tau_31_s, tau_42_s))
    phi = float(np.arcsin(min(s, 1.0)))
    return az, float(np.pi / 2 - phi)


# a Newton step shorter than this (|v| units; ~0.1 deg) is taken without evaluating the
# response again: 96 % of the second steps on the 10 m square are (median 2e-4)
_NEWTON_LAST_STEP = 2e-3


def _fft_length(n: int) -> int:
    """A fast FFT length >= n: 2^k, 3 * 2^k or 5 * 2^k when within 10 % of scipy's next_fast_len.

    pocketfft's radix-2 kernels beat its radix-5 ones: 3072 points take ~20 % less than
    3000, and 2560 (one radix-5 pass) ~20 % less than 2500, for the same padded 50 ms
    frame (measured, 6 channels, float32).
    """
    fast = sfft.next_fast_len(n, real=True)
    smooth = [m for m in (k * 2 ** int(np.ceil(np.log2(n / k))) for k in (1, 3, 5)) if m >= n]
    best = min(smooth)
    return best if best <= 1.1 * fast else fast


def _phat(c: np.ndarray, beta: float) -> np.ndarray:
    mag = np.abs(c)
    floor = 1e-12 * mag.max() + 1e-30  # (float32: 1e-300 would underflow)
    if beta == 1.0:
        return c * (1.0 / (mag + floor))
    return c * (1.0 / (mag + floor) ** beta)


def lag_phasors(omega_rad_s: np.ndarray, sample_rate_hz: float, lmax: int) -> np.ndarray:
    """``exp(j w_f l / fs)`` for the band bins and lags -lmax..lmax [shape=(n_bins, 2 lmax + 1)]."""
    return np.exp(1j * np.outer(omega_rad_s / sample_rate_hz, np.arange(-lmax, lmax + 1)))


def gcc_table(c_hat: np.ndarray, phasors: np.ndarray) -> np.ndarray:
    """GCC at integer lags: ``R(l) = sum_f Re[C_f exp(j w_f l / fs)]`` [shape=(n_pairs, n_lags)].

    A matrix product over the band bins only (cheaper than an inverse FFT when the band
    is a few hundred bins and the lags a few dozen); ``phasors`` from :func:`lag_phasors`.
    """
    return (c_hat @ phasors).real


def _lag_mask(lmax: int, max_lag: np.ndarray) -> np.ndarray:
    """0 where a pair's lag is physically possible (|l| <= max_lag + 1), -inf elsewhere [shape=(n_pairs, 2 lmax + 1)]."""
    lags = np.arange(-lmax, lmax + 1, dtype=float)
    return np.where(np.abs(lags)[None, :] <= (max_lag[:, None] + 1.0), 0.0, -np.inf).astype(np.float32)


_PM1 = np.array([-1, 0, 1])


def _table_peaks(seg: np.ndarray, lmax: int, max_lag: np.ndarray, norm: np.ndarray,
                 mask: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Parabolic peak of GCC tables at lags -lmax..lmax: (lag in samples, normalised height).

    ``mask``: :func:`_lag_mask` of ``max_lag`` when the caller has it precomputed.
    """
    k = np.argmax(seg + (_lag_mask(lmax, max_lag) if mask is None else mask), axis=1)
    k = np.minimum(np.maximum(k, 1), seg.shape[1] - 2)
    y0, y1, y2 = np.take_along_axis(seg, k[:, None] + _PM1, axis=1).T
    den = y0 - 2 * y1 + y2
    delta = np.where(den < 0, 0.5 * (y0 - y2) / np.where(den < 0, den, -1.0), 0.0)
    delta = np.minimum(np.maximum(delta, -0.5), 0.5)
    height = (y1 - 0.25 * (y0 - y2) * delta) / np.maximum(norm, 1e-300)
    return (k - lmax) + delta, height


def gcc_phat(
    x_i: np.ndarray,
    x_j: np.ndarray,
    sample_rate_hz: float,
    *,
    max_tau_s: float,
    band_hz: tuple[float, float] = (0.0, np.inf),
    phat_beta: float = 1.0,
) -> tuple[float, float]:
    """GCC-PHAT delay of one pair: ``(tau_s, height)`` with tau_s = t_i - t_j.

    Hann-windowed, band-limited to ``band_hz``, searched over ``|tau| <= max_tau_s``,
    parabolic sub-sample peak; ``height`` is the peak of the normalised GCC (1 for a
    perfectly coherent pair, ~0 for unrelated noise). The same code as
    :class:`DoaEstimator` uses for every pair.
    """
    x = np.stack([np.asarray(x_i, float), np.asarray(x_j, float)])
    n = x.shape[1]
    max_lag = max_tau_s * sample_rate_hz
    lmax = int(np.ceil(max_lag)) + 2
    n_fft = sfft.next_fast_len(n + 2 * lmax, real=True)
    w = np.hanning(n + 2)[1:-1]
    spec = sfft.rfft((x - x.mean(axis=1, keepdims=True)) * w, n_fft, axis=-1)
    f = np.fft.rfftfreq(n_fft, 1.0 / sample_rate_hz)
    k = np.nonzero((f >= band_hz[0]) & (f <= band_hz[1]))[0]
    table = gcc_table(_phat(spec[0, k] * np.conj(spec[1, k]), phat_beta)[None, :],
                      lag_phasors(2 * np.pi * f[k], sample_rate_hz, lmax))
    lag, h = _table_peaks(table, lmax, np.array([max_lag]), np.array([float(len(k))]))
    return float(lag[0] / sample_rate_hz), float(h[0])


# echo_arrivals: the microphones' delays of one echo lie within this many samples of their
# median (6-mic ReSpeaker: +-6.5 samples per unit of direction difference; measured with 16
# on the turn tuning renders)
_ECHO_SPREAD = 16.0


class EchoCanceller:
    """Removes the strongest discrete echoes of each microphone (ceiling, near walls).

    Why: a first-order image source (the ceiling above a low drone, amplitude b ~ 0.3) is
    the same rotor noise ``T`` = 2-12 ms later from a much higher elevation. Its own
    cross-spectra (the ``b^2`` term of GCC-PHAT, at small lags where the direct TDoAs are)
    pull the steered-response maximum toward it; at low elevation a shift of |v| by 0.003
    is already 1.5 deg (``d el = -d|v| / sin(el)``). The direct x echo cross-terms sit at
    lags near ``T``, far outside the +-13-sample TDoA search, so they do not bias; the echo
    must be removed before the cross-spectra are formed.

    Model per microphone: ``x(t) = s(t) + b s(t - T)`` with ``s`` broadband and not
    onset-bearing (but periodic: see below). Its spectrally whitened autocorrelation ``rho(l)`` (whitening by
    a ``smooth_bins`` moving-average envelope of ``|X|^2``, which flattens colour and tones
    but keeps the echo's ripple of period ``1/T``) peaks at ``l = T`` with
    ``rho = b / (1 + b^2)`` (scaled by the overlap ``(n - T) / n`` of a finite frame), so
    ``b = (1 - sqrt(1 - 4 rho^2)) / (2 rho)``; ``T`` is refined by a parabola (sub-sample).
    The inverse-echo filter ``y(t) = x(t) - b x(t - T)`` (applied as
    ``Y = X (1 - b exp(-j w T))`` on a grid padded by the largest lag, so the shift is
    linear, not circular) leaves ``-b^2 s(t - 2T)``: the echo's power drops from ``b^2`` to
    ``b^4``. Several echoes come from one autocorrelation: its ``n_echo`` largest peaks,
    each outside a stronger one's main lobe; with ``S = 1 + sum b_i^2`` as the zero-lag
    value, ``rho_i = b_i / S`` and ``S = (1 - sqrt(1 - 4R)) / 2R`` (``R = sum rho_i^2``),
    and the filters multiply. (Re-estimating after each removal, one inverse FFT per
    echo, measured no better on tools/bench_doa.py and cost ~0.1 ms more.) This is a one-tap form of
    delayed linear prediction (the prediction delay of WPE dereverberation; Nakatani et
    al. 2010, "Speech dereverberation based on variance-normalized delayed linear
    prediction", IEEE TASLP 18(7)); multi-tap predictors (13 taps around T) measured no
    better on the 18 m hall render and cost 5x more. The first ``T`` samples of a frame
    keep their echo (no earlier audio); the Hann window weighs them little.

    The rotor sound is periodic at the BPF (four rotors' harmonics), and the whitening's
    envelope (31 bins of 11.7 Hz) is wider than the harmonics' spacing, so the
    autocorrelation also peaks at ``k fs / BPF`` in every room: in the 18 m hall renders the
    second "echo" sat at 146 samples (48 kHz / 328 Hz) in most windows, and the ceiling's,
    which lifts a far drone's elevation, was found in 19 % of the windows 10-13 m out
    (``tools/echo_lags.py``). Given the period (``period_samples``: the previous window's BPF
    with ``DoaConfig.echo_skip_bpf``), lags within 2 % plus a main lobe of its multiples are
    not searched: the ceiling's is then found in 80 % of those windows. Off by default: the
    tracker's elevation tables and NLoS rules were measured with the ceiling echo mostly left
    in, and the NLoS square (whose track leans on the ceiling image) and the warehouse got
    worse with it (README, development notes).

    Echoes shorter than ``lag_s[0]`` (the floor under an array on the floor: a few
    samples) are inseparable in time and left alone. The filter acts only on the
    ``apply_hz`` band (the DoA band); the returned audio is for the DoA only.
    """

    def __init__(
        self,
        *,
        sample_rate_hz: float,
        n_samples: int,
        n_echo: int = 2,
        lag_s: tuple[float, float] = (0.002, 0.012),
        search_hz: tuple[float, float] = (1000.0, 12000.0),
        apply_hz: tuple[float, float] = (400.0, 12000.0),
        smooth_bins: int = 31,
    ) -> None:
        if n_echo < 0:
            raise ConfigError(f"echo_cancel={n_echo}; expected >= 0 echoes")
        if not 0 < lag_s[0] < lag_s[1] or lag_s[1] * sample_rate_hz >= n_samples / 2:
            raise ConfigError(f"echo_lag_s={lag_s}; expected 0 < min < max < half the window ({n_samples / sample_rate_hz / 2:g} s)")
        self.fs = float(sample_rate_hz)
        self.n = int(n_samples)
        self.n_echo = int(n_echo)
        self.l1 = max(2, int(round(lag_s[0] * self.fs)))
        self.l2 = int(round(lag_s[1] * self.fs))
        self.nf = _fft_length(self.n + self.l2 + 4)
        f = np.fft.rfftfreq(self.nf, 1.0 / self.fs)
        ia = np.nonzero((f >= apply_hz[0]) & (f <= min(apply_hz[1], 0.45 * self.fs)))[0]
        fa = f[ia]
        iss = np.nonzero((fa >= search_hz[0]) & (fa <= search_hz[1]))[0]  # within apply
        if len(iss) < 4 * smooth_bins:
            raise ConfigError(f"echo search band {search_hz} Hz holds {len(iss)} bins; needs >= {4 * smooth_bins}")
        self.apply = slice(int(ia[0]), int(ia[-1]) + 1)
        self.search = slice(int(iss[0]), int(iss[-1]) + 1)
        # the echo filter's phasors exp(-j w_k T) over the apply bins k = k0 + a B + b, as the
        # outer product exp(-j (k0 + a B) dw T) exp(-j b dw T): cos/sin of ~2 sqrt(n_bins)
        # phases per echo, exact in float64, instead of one per bin
        n_apply = len(ia)
        self._block = int(np.ceil(np.sqrt(n_apply)))
        n_blocks = int(np.ceil(n_apply / self._block))
        dw = 2 * np.pi / self.nf  # rad per sample of delay, per bin
        self._w_blocks = (ia[0] + self._block * np.arange(n_blocks)) * dw
        self._w_within = np.arange(self._block) * dw
        self.smooth = int(smooth_bins)
        self.detect_sigma = 4.0
        self.exclude = max(2, int(np.ceil(self.fs / (search_hz[1] - search_hz[0]))))  # the peak's main lobe
        self._lobe = np.arange(-self.exclude, self.exclude + 1)
        self.two_b_over_fs = 2.0 * (min(search_hz[1], 0.45 * self.fs) - search_hz[0]) / self.fs
        self._w = np.zeros((0, len(f)), np.float32)  # the whitened power, zero outside the band
        self._last: tuple[np.ndarray, np.ndarray, int] | None = None  # the last frame's (r, r0, n)

    def __call__(self, x: np.ndarray, *, info: list | None = None, half_rate: bool = False,
                 period_samples: float | None = None) -> np.ndarray:
        """Echo-cancelled copy of ``x`` [shape=(n_mics, n_samples)] (DC-free input; float32, or ``x`` itself when no echo is found).

        ``info``, if given, receives ``(lag_samples, b)`` per microphone for each echo.
        ``half_rate``: return the echo-cancelled frame band-limited below fs / 4 and at half
        the sample rate, ``2 y(2u)`` [shape=(n_mics, n_samples // 2)] (every second sample
        of the band below fs / 4, from an inverse transform of half the length; the 2 is
        the sum over half the samples; only a windowed spectrum below fs / 4 should be
        taken of it). ``x`` itself still comes back when no echo is found.
        ``period_samples``: the rotor sound's period (fs / BPF), if known: lags near its
        multiples are not searched (see the class docstring).
        """
        if self.n_echo == 0:
            return x
        n_mics, n = x.shape
        spec = sfft.rfft(x.astype(np.float32, copy=False), self.nf, axis=-1)  # complex64
        xa = spec[:, self.apply]  # a view (the band is a slice): filtered in place
        ss = self.search
        if self._w.shape[0] != n_mics:
            self._w = np.zeros((n_mics, self.nf // 2 + 1), np.float32)
        w_full = self._w
        cols = slice(self.apply.start + ss.start, self.apply.start + ss.stop)
        # one whitened autocorrelation per microphone; its n_echo largest peaks (each at
        # least `exclude` samples from a stronger one: the main lobe of the 1-12 kHz band)
        xs = xa[:, ss]
        p = np.square(np.abs(xs))
        env = uniform_filter1d(p, self.smooth, axis=1, mode="nearest")
        np.divide(p, np.maximum(env, 1e-30, out=env), out=w_full[:, cols])
        r = sfft.irfft(w_full, self.nf, axis=-1)
        r0 = np.maximum(r[:, 0].astype(float), 1e-30)
        self._last = (r, r0, n)   # (for last_peaks)
        # the n_echo peak lags [shape=(n_mics, n_echo)], then every peak's detection at once
        lag, rho = self._peaks(r[:, self.l1:self.l2], r0, self.n_echo, period_samples)
        # Detection: without an echo, rho ~ N(0, 1 / n_eff) with n_eff = 2 B (n - lag) / fs
        # independent samples in the searched band B; its largest value over the searched
        # lags reaches ~3.5 sigma, so only rho above detect_sigma counts
        overlap = np.maximum(n - lag, 1.0)
        rho = rho * (rho * np.sqrt(self.two_b_over_fs * overlap) > self.detect_sigma) * (n / overlap)
        rho = np.maximum(rho, 0.0)
        # x = s + sum_i b_i s(t - T_i): r(0) = 1 + sum b^2 =: S and r(T_i) = b_i, so
        # rho_i = b_i / S; with R = sum rho^2, S = 1 + R S^2 gives S = (1 - sqrt(1 - 4R)) / 2R
        # (one echo: b = (1 - sqrt(1 - 4 rho^2)) / (2 rho))
        big_r = np.minimum((rho * rho).sum(axis=1, keepdims=True), 0.24)
        b = rho * (1 - np.sqrt(1 - 4 * big_r)) / (2 * np.maximum(big_r, 1e-12))
        if info is not None:
            info.extend((lag[:, e], b[:, e]) for e in range(self.n_echo))
        if not (b > 0).any():  # no echo found: the input as it is
            return x
        # y = x prod_i (1 - b_i exp(-j w T_i)) (b_i = 0: a factor of exactly 1)
        za = np.exp(-1j * lag[:, :, None] * self._w_blocks).astype(np.complex64)
        zb = (b[:, :, None] * np.exp(-1j * lag[:, :, None] * self._w_within)).astype(np.complex64)
        bz = (za[:, :, :, None] * zb[:, :, None, :]).reshape(n_mics, self.n_echo, -1)[:, :, : xa.shape[1]]
        fac = 1.0 - bz[:, 0]
        for e in range(1, self.n_echo):
            fac *= 1.0 - bz[:, e]
        xa *= fac
        if half_rate:
            h = self.nf // 4   # fs / 4: the half rate's Nyquist bin, left out
            spec[:, h] = 0.0
            return sfft.irfft(spec[:, : h + 1], 2 * h, axis=-1)[:, : n // 2]
        return sfft.irfft(spec, self.nf, axis=-1)[:, :n]

    def _peaks(self, seg: np.ndarray, r0: np.ndarray, n_peaks: int,
               period_samples: float | None) -> tuple[np.ndarray, np.ndarray]:
        """The ``n_peaks`` largest peaks of each row of ``seg`` (the autocorrelation from lag
        ``l1`` on), each outside a stronger one's main lobe and, given the rotors' period,
        outside its multiples: (lag in samples, parabola-refined; rho = peak / zero-lag value,
        not yet corrected for the frame's overlap) [shape=(n_mics, n_peaks)]."""
        width = seg.shape[1]
        rows = np.arange(seg.shape[0])[:, None]
        ks = []
        search = seg
        if period_samples is not None and period_samples > 0:
            search = seg.copy()
            for j in range(1, int((self.l1 + width) / period_samples) + 1):
                # the rotors' own period: +-2 % (four rotors, not one tone) and a main lobe
                mid, half = j * period_samples - self.l1, self.exclude + 0.02 * j * period_samples
                search[:, max(int(mid - half), 0):max(int(mid + half) + 1, 0)] = -np.inf
        for e in range(n_peaks):
            k = np.minimum(np.maximum(search.argmax(axis=1), 1), width - 2)
            ks.append(k)
            if e + 1 < n_peaks:  # the next peak: away from this one's main lobe
                search = seg.copy() if search is seg else search
                cut = self._lobe[None, :] + k[:, None]
                search[rows, np.minimum(np.maximum(cut, 0), width - 1)] = -np.inf
        k = np.stack(ks, axis=1)
        y0, y1, y2 = np.moveaxis(seg[rows[:, :, None], k[:, :, None] + _PM1].astype(float), 2, 0)
        den = np.minimum(y0 - 2 * y1 + y2, -1e-30)  # a maximum: den < 0
        delta = np.minimum(np.maximum(0.5 * (y0 - y2) / den, -0.5), 0.5)
        return self.l1 + k + delta, (y1 - 0.25 * (y0 - y2) * delta) / r0[:, None]

    def last_peaks(self, n_peaks: int, max_lag_samples: int,
                   period_samples: float | None) -> tuple[np.ndarray, np.ndarray] | None:
        """The last frame's ``n_peaks`` strongest autocorrelation peaks per microphone up to
        ``max_lag_samples`` (at most half the frame), the rotors' period left out, with no
        detection threshold: (lag in samples, rho corrected for the overlap)
        [shape=(n_mics, n_peaks)]; None before the first frame. For measuring echo delays
        (:meth:`DoaEstimator.echo_arrivals`), not for cancelling them: a weak peak that is
        no echo of the drone's is told by its pattern over the microphones, which a
        threshold per microphone cannot see. Lags past ``nf - n`` also see the
        autocorrelation's circular wrap, whose overlap there is under an eighth of a frame."""
        if self._last is None:
            return None
        r, r0, n = self._last
        hi = min(int(max_lag_samples), n // 2, self.nf - 2)
        if hi - self.l1 < 3 * self.exclude * n_peaks:
            return None
        lag, rho = self._peaks(r[:, self.l1:hi], r0, n_peaks, period_samples)
        return lag, rho * (n / np.maximum(n - lag, 1.0))


class DoaEstimator:
    """GCC-PHAT + least-squares (+ SRP-PHAT Newton) DoA for one planar array.

    Precomputes pairs, band weights and FFT sizes for frames of ``n_samples``; call
    :meth:`estimate` per frame ``[shape=(n_mics, n_samples)]``.
    """

    def __init__(
        self,
        geometry: ArrayGeometry,
        *,
        sample_rate_hz: float,
        speed_of_sound_m_s: float,
        n_samples: int,
        config: DoaConfig = DoaConfig(),
    ) -> None:
        _check_planar(geometry)
        self.geometry = geometry
        self.fs = float(sample_rate_hz)
        self.c = float(speed_of_sound_m_s)
        self.config = config
        self.n_samples = int(n_samples)
        mics = np.asarray(geometry.mics_m, float)
        self.pairs = array_pairs(geometry.n_mics)
        self.diff_m = mics[self.pairs[:, 0], :2] - mics[self.pairs[:, 1], :2]
        self.dist_m = np.hypot(self.diff_m[:, 0], self.diff_m[:, 1])
        if np.any(self.dist_m < 1e-4):
            raise ConfigError(f"geometry {geometry.name}: two microphones at the same place")
        self.max_lag = self.dist_m / self.c * self.fs
        # an echo's delay at microphone m (samples): T0 - (w . r_m) fs / c, w the in-plane
        # difference of its arrival direction and the direct sound's (echo_arrivals)
        self._echo_design = np.column_stack([np.ones(len(mics)), -mics[:, :2] * self.fs / self.c])
        self._echo_pinv = np.linalg.pinv(self._echo_design)   # (every microphone in: the usual case)
        self._echo_fresh = False   # the canceller saw the frame of the last spectra()
        pad = 2 * int(np.ceil(self.max_lag.max())) + 4
        self.n_fft = _fft_length(max(config.fft_oversample, 1) * self.n_samples + pad)
        self.window = np.hanning(self.n_samples + 2)[1:-1].astype(np.float32)
        f = np.fft.rfftfreq(self.n_fft, 1.0 / self.fs)
        lo, hi = config.band_hz
        hi = min(hi, 0.45 * self.fs)
        c_lo = min(config.coarse_min_hz, lo)
        self.echo = EchoCanceller(
            sample_rate_hz=self.fs, n_samples=self.n_samples, n_echo=config.echo_cancel, lag_s=config.echo_lag_s,
            search_hz=(lo, hi), apply_hz=(c_lo, hi), smooth_bins=config.echo_smooth_bins,
        ) if config.echo_cancel else None
        # the band ends at fs / 4 or below (12 kHz at 48 kHz): the echo-cancelled frame goes
        # back to the time domain at half the rate, and its windowed spectrum is taken there
        # (half of two transforms; :meth:`spectra`). The bins within 3 of fs / 4 are left
        # out: the window's main lobe would fold them about the half rate's Nyquist.
        self._decimate = (self.echo is not None and hi <= 0.25 * self.fs and self.n_samples % 2 == 0
                          and self.n_fft % 2 == 0 and self.echo.nf % 4 == 0)
        if self._decimate:
            hi = min(hi, 0.25 * self.fs - 3 * self.fs / self.n_fft)
            self.window_half = np.ascontiguousarray(self.window[::2])
        # spectra cover both bands; the fine (SRP/Newton) band is a subset of them
        # float32 spectra and tables: every sum here is over <= ~600 bins of unit-magnitude
        # terms (relative error ~1e-6, far below a frame's noise) at half the memory traffic
        ib = np.nonzero((f >= c_lo) & (f <= hi))[0]
        if len(ib) == 0:
            raise ConfigError(f"DoA band {config.band_hz} Hz holds no bins at {self.fs:g} Hz")
        self.bins = slice(int(ib[0]), int(ib[-1]) + 1, max(1, config.bin_stride))
        fb_all = f[self.bins]
        fine = np.nonzero(fb_all >= lo)[0]
        self.fine = slice(int(fine[0]) if len(fine) else len(fb_all), len(fb_all))
        if len(fine) < 4:
            raise ConfigError(f"DoA band {config.band_hz} Hz holds fewer than 4 bins at {self.fs:g} Hz")
        fb = fb_all[self.fine]
        self.omega = 2 * np.pi * fb
        self.omega_sq = self.omega**2
        self.omega32 = self.omega.astype(np.float32)
        self.omega_sq32 = self.omega_sq.astype(np.float32)
        alias_hz = self.c / (2 * self.dist_m)
        top = np.minimum(alias_hz, config.coarse_max_hz)
        self.coarse_w = ((fb_all[None, :] <= top[:, None]) & (fb_all[None, :] >= config.coarse_min_hz)).astype(np.float32)
        self.coarse_norm = np.maximum(self.coarse_w.sum(axis=1), 1.0)
        self.lmax = int(np.ceil(self.max_lag.max())) + 2
        self.lag_exp_all = lag_phasors(2 * np.pi * fb_all, self.fs, self.lmax).astype(np.complex64)  # (n_bins, n_lags)
        self._lag_exp_fine = np.ascontiguousarray(self.lag_exp_all[self.fine])
        self.fine_mask = np.zeros(len(fb_all), np.float32)
        self.fine_mask[self.fine] = 1.0
        step = config.grid_step
        gx = np.arange(-1.0, 1.0 + 1e-9, step)
        vx, vy = np.meshgrid(gx, gx, indexing="ij")
        inside = vx**2 + vy**2 <= 1.0 + 1e-9
        self.grid_v = np.stack([vx[inside], vy[inside]], axis=1)
        lag = -(self.grid_v @ self.diff_m.T) / self.c * self.fs + self.lmax  # (G, P) in table units
        i0 = np.clip(np.floor(lag).astype(int), 0, 2 * self.lmax - 1)
        frac = lag - i0
        flat_i0 = i0 + (2 * self.lmax + 1) * np.arange(len(self.pairs))[None, :]
        # the coarse SRP over the grid: linear interpolation of every pair's lag table,
        # summed over pairs, as one sparse (G, n_pairs * n_lags) matrix on the flat table
        n_grid, n_pairs = flat_i0.shape
        self.grid_srp = scipy.sparse.csr_matrix(
            (np.stack([1.0 - frac, frac], axis=2).ravel(),
             (np.repeat(np.arange(n_grid), 2 * n_pairs), np.stack([flat_i0, flat_i0 + 1], axis=2).ravel())),
            shape=(n_grid, n_pairs * (2 * self.lmax + 1)), dtype=np.float32,  # the float32 tables' precision
        )
        every = np.arange(len(self.pairs))
        self._all = (every, self.pairs[:, 0], self.pairs[:, 1], self.coarse_w, self.max_lag, self.coarse_norm, self.diff_m)
        # all pairs live (the usual case): the lag mask and the stacked (coarse, fine) band
        # weights of the one GCC-table product, precomputed (a pair subset takes its rows)
        self._mask_all = _lag_mask(self.lmax, self.max_lag)
        self._spans_all = _spans_plane(self.diff_m)
        self._tables_w_all = np.stack([self.coarse_w, np.broadcast_to(self.fine_mask, self.coarse_w.shape)]).astype(np.complex64)

    def spectra(self, frame: np.ndarray, *, dc_free: bool = False, bpf_hz: float | None = None) -> np.ndarray:
        """Hann-windowed spectra of the frame (its mean removed unless ``dc_free``), band bins only [shape=(n_mics, n_bins)].

        A full-length frame is first echo-cancelled (``DoaConfig.echo_cancel``); ``bpf_hz``,
        the drone's latest BPF, keeps the rotors' own period out of the echo search when
        ``DoaConfig.echo_skip_bpf`` is set.
        """
        x = frame if dc_free else frame - frame.mean(axis=1, keepdims=True)
        self._echo_fresh = self.echo is not None and x.shape[1] == self.n_samples
        if self._echo_fresh:
            period = self._period(bpf_hz) if self.config.echo_skip_bpf else None
            x = self.echo(x, half_rate=self._decimate, period_samples=period)
            if 2 * x.shape[1] == self.n_samples:  # at half the rate: the same bins, half the work
                return sfft.rfft(x * self.window_half, self.n_fft // 2, axis=-1)[:, self.bins]
        return sfft.rfft(x.astype(np.float32, copy=False) * self.window, self.n_fft, axis=-1)[:, self.bins]

    def _period(self, bpf_hz: float | None) -> float | None:
        """The rotors' period in samples, fs / BPF (None without a BPF)."""
        return self.fs / bpf_hz if bpf_hz is not None and bpf_hz > 0 else None

    def echo_arrivals(self, doa: DoaEstimate, *, live: np.ndarray | None = None,
                      bpf_hz: float | None = None) -> tuple[EchoArrival, ...]:
        """The echoes in the frame of the last :meth:`spectra`, up to ``DoaConfig.echo_arrivals``,
        strongest slot first; () without the echo canceller or for a short frame.

        Each microphone's strongest autocorrelation peaks (``EchoCanceller.last_peaks``, to
        ``echo_arrival_lag_s``, the rotors' period left out given ``bpf_hz``) are grouped by
        rank: the microphones whose k-th peak lies within ``_ECHO_SPREAD`` samples of the
        median k-th make one echo, if at least four do. A plane wave fitted to their delays,
        ``T0 - (w . r_m) fs / c``, gives the delay at the centre and, with the direct
        sound's direction, the echo's: ``u_xy + w``. Peaks of noise do not line up as a
        plane wave (``rms_s``); the ceiling's echo comes from the drone's azimuth and from
        higher up, which is how the tracker knows it.
        """
        k = self.config.echo_arrivals
        if k <= 0 or not self._echo_fresh:
            return ()
        peaks = self.echo.last_peaks(k, int(round(self.config.echo_arrival_lag_s * self.fs)), self._period(bpf_hz))
        if peaks is None:
            return ()
        lags, rhos = peaks
        heard_m = [True] * lags.shape[0] if live is None else [bool(h) for h in live]
        ux, uy = doa.unit_xyz[:2].tolist()
        out = []
        # (a handful of microphones: Python lists and one small matrix product per echo beat
        # numpy's per-call overhead of median, lstsq and solve)
        for lag, rho in zip(lags.T.tolist(), rhos.T.tolist()):
            heard = sorted(v for v, h in zip(lag, heard_m) if h)
            if len(heard) < 4:
                continue
            mid = len(heard) // 2
            med = heard[mid] if len(heard) % 2 else 0.5 * (heard[mid - 1] + heard[mid])
            ok = [h and abs(v - med) < _ECHO_SPREAD for v, h in zip(lag, heard_m)]
            n_ok = sum(ok)
            if n_ok < 4:
                continue
            y = np.array([v for v, o in zip(lag, ok) if o])
            if n_ok == len(lag):
                sol = self._echo_pinv @ y
                a = self._echo_design
            else:
                a = self._echo_design[np.array(ok)]
                sol = np.linalg.lstsq(a, y, rcond=None)[0]
            res = a @ sol - y
            out.append(EchoArrival(float(sol[0]) / self.fs, (ux + float(sol[1]), uy + float(sol[2])),
                                   math.sqrt(float(res @ res) / n_ok) / self.fs,
                                   sum(r for r, o in zip(rho, ok) if o) / n_ok))
        return tuple(out)

    def estimate(self, spec: np.ndarray, *, live: np.ndarray | None = None) -> DoaEstimate | None:
        """DoA from band spectra (:meth:`spectra`); ``live`` masks microphones to ignore.

        Returns None when the live microphones cannot span the plane.
        """
        every_pair = live is None or bool(live.all())
        if every_pair:
            sel, p0, p1, cw, ml, cn, d = self._all
        else:
            sel = np.nonzero(live[self.pairs[:, 0]] & live[self.pairs[:, 1]])[0]
            if len(sel) < 2:
                return None
            p0, p1 = self.pairs[sel, 0], self.pairs[sel, 1]
            cw, ml, cn, d = self.coarse_w[sel], self.max_lag[sel], self.coarse_norm[sel], self.diff_m[sel]
        if self.config.phat_beta == 1.0:
            # PHAT whitens each pair: C_ij / |C_ij| = X^_i conj(X^_j), X^ = X / |X|; whitening
            # the channels first touches n_mics rows instead of n_pairs
            mag = np.abs(spec)
            xh = spec * (1.0 / (mag + (1e-6 * float(mag.max()) + 1e-30)))
            c_hat = xh[p0] * np.conj(xh[p1])
        else:
            c_hat = _phat(spec[p0] * np.conj(spec[p1]), self.config.phat_beta)
        srp = self.config.method == "srp"
        # per-pair peaks, band-limited below each pair's aliasing limit (and, for the SRP
        # grid, the fine band's lag table: both from one matrix product)
        if srp and not self.config.ls_start:
            if not (self._spans_all if every_pair else _spans_plane(d)):
                return None   # (a line array: no direction in the plane)
            v = self._grid_start(gcc_table(c_hat[:, self.fine], self._lag_exp_fine), sel, None)
        else:
            if not srp:
                weighted = c_hat * cw
            else:
                w = self._tables_w_all if every_pair else self._tables_w_all[:, sel]
                weighted = (c_hat[None] * w).reshape(2 * len(sel), -1)
            tables = gcc_table(weighted, self.lag_exp_all)
            lag, height = _table_peaks(tables[: len(sel)], self.lmax, ml, cn, self._mask_all if every_pair else None)
            tau = lag / self.fs
            wts = np.minimum(np.maximum(height, 0.02), 1.0) ** 2
            try:
                _, _, v = ls_doa(d, tau, self.c, weights=wts)
            except AudioFormatError:
                return None
            if srp:
                v = self._grid_start(tables[len(sel):], sel, v)
        c_hat = c_hat[:, self.fine]
        parts = (np.ascontiguousarray(c_hat.real, np.float32), np.ascontiguousarray(c_hat.imag, np.float32))
        v, j, g_tau, h_tau = self._refine(parts, d, v, self.config.refine_iterations if self.config.refine else 0)
        r = math.hypot(v[0], v[1])
        if r > 1.0:
            v = v / r
        az, el = _angles(v)
        # sharpness: the normalised steered response at the answer (1: every pair and bin in
        # phase); residual: rms distance from each pair's fitted TDoA to its own nearest GCC
        # peak (one Newton step on the pair's GCC, whole band)
        sharp = min(max(j / (len(sel) * len(self.omega)), 0.0), 1.0)
        off = np.minimum(np.abs(np.where(h_tau < 0, -g_tau / np.where(h_tau < 0, h_tau, -1.0), 1.0 / self.fs)), 2.0 / self.fs)
        resid = math.sqrt(float(np.dot(off, off)) / len(off))
        # quality: coherence of the fit, discounted by the pair misfit (0.25 sample scale)
        q = math.sqrt(sharp) * math.exp(-((resid * self.fs / 0.25) ** 2))
        return DoaEstimate(az, el, min(max(float(q), 0.0), 1.0), sharpness=sharp, residual_s=resid)

    def _grid_start(self, table: np.ndarray, sel: np.ndarray, v_ls: np.ndarray | None) -> np.ndarray:
        """The best coarse SRP grid point (linear interpolation of the lag table), or the LS
        answer ``v_ls`` when it scores better (None: the grid alone)."""
        if len(sel) == len(self.pairs):
            full = table
        else:
            full = np.zeros((len(self.pairs), table.shape[1]), table.dtype)
            full[sel] = table
        srp = self.grid_srp @ full.ravel()
        k = int(np.argmax(srp))
        if v_ls is None:
            return self.grid_v[k].copy()
        # score the LS answer the same way
        lag = -(self.diff_m @ v_ls) / self.c * self.fs + self.lmax
        j0 = np.minimum(np.maximum(np.floor(lag).astype(int), 0), 2 * self.lmax - 1)
        f = lag - j0
        rows = np.arange(len(self.pairs))
        s_ls = float((full[rows, j0] * (1 - f) + full[rows, j0 + 1] * f).sum())
        return v_ls if s_ls >= srp[k] else self.grid_v[k].copy()

    def _response(self, c_parts: tuple[np.ndarray, np.ndarray], d: np.ndarray, v: np.ndarray) -> tuple:
        """J(v), its gradient and Hessian in v, and per pair dR/dtau, d2R/dtau2 (exact, continuous GCC).

        ``c_parts`` = (Re, Im) of the PHAT cross-spectra in float32: the phases w tau are
        below ~25 rad, where float32 cos/sin (vectorised, ~8x faster than complex exp) err
        by ~2e-6 rad, far below what a frame resolves.
        """
        cr, ci = c_parts
        tau = (-(d @ v) / self.c).astype(np.float32)
        ph = np.multiply.outer(tau, self.omega32)
        cs, sn = np.cos(ph), np.sin(ph)
        re = cr * cs - ci * sn
        im = cr * sn + ci * cs
        j = float(re.sum(dtype=np.float64))
        g_tau = -(im @ self.omega32).astype(float)
        h_tau = -(re @ self.omega_sq32).astype(float)
        grad = -(d.T @ g_tau) / self.c
        hess = (d.T * h_tau) @ d / self.c**2
        return j, grad, hess, g_tau, h_tau

    def _refine(self, c_hat: tuple[np.ndarray, np.ndarray], d: np.ndarray, v0: np.ndarray, iterations: int) -> tuple:
        """Newton ascent of J(v) from v0; stops at a non-concave point, a fall or convergence.

        Returns (v, J, dR/dtau, d2R/dtau2) at the best point (the last short step's values
        extrapolated to it).
        """
        vx, vy = float(v0[0]), float(v0[1])
        j0, grad, hess, g_tau, h_tau = self._response(c_hat, d, v0)
        best_j, best_v, best_gh = j0, (vx, vy), (g_tau, h_tau)
        for _ in range(iterations):
            (a, b), (_, c2) = hess.tolist()
            gx, gy = grad.tolist()
            det = a * c2 - b * b
            if not (a < 0 and det > 0):  # not inside a maximum's basin: keep what we have
                break
            sx, sy = -(c2 * gx - b * gy) / det, -(a * gy - b * gx) / det
            size = math.hypot(sx, sy)
            if size > 0.2:
                break
            ox, oy = vx, vy   # the best point so far: the step starts there
            vx, vy = vx + sx, vy + sy
            r = math.hypot(vx, vy)
            if r > 1.0:
                vx, vy = vx / r, vy / r
            if size < _NEWTON_LAST_STEP:
                # close enough for the quadratic model: take the step without evaluating J
                # again (the next step would be ~size^2 / 0.1, below 1e-4 deg) and move J and
                # the pairs' dR/dtau to the new point to first order (d tau = -d . dv / c)
                dx, dy = vx - ox, vy - oy
                best_j += gx * dx + gy * dy + 0.5 * (a * dx * dx + 2 * b * dx * dy + c2 * dy * dy)
                best_gh = (best_gh[0] - best_gh[1] * ((d @ np.array([dx, dy])) / self.c), best_gh[1])
                best_v = (vx, vy)
                break
            j, grad, hess, g_tau, h_tau = self._response(c_hat, d, np.array([vx, vy]))
            if j < best_j:
                break
            best_j, best_v, best_gh = j, (vx, vy), (g_tau, h_tau)
        return np.array(best_v), best_j, best_gh[0], best_gh[1]
