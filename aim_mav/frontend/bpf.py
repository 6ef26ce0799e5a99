"""Blade-passing frequency: harmonic families, sub-bin precision, octave guards.

Spectrum. ``P(f) = |FFT(hann . x)|^2`` of the frequency window (``pad_factor``: 1, no padding, by default), the
noise floor ``N(f)`` the mean noise power estimated from a low percentile per 100 Hz block, and the peaks of
``Z = P / N`` above ``peak_snr_db``; each peak's frequency is refined by a parabola through
log P at the peak and its neighbours (Gaussian-window interpolation: bias up to a few % of
a bin without padding, i.e. a few tenths of a Hz on a harmonic with 10 Hz bins at 0.1 s,
and k times less on the fundamental it implies; 2x or 4x padding cost time and changed
no benchmark figure by more than 0.1 % of the BPF).

Fundamental. Candidates ``f0 = f_peak / k`` (k = 1..n_harmonics) inside the search band
(the profile's ``bpf_range_hz``, or ``search_hz`` without a profile) are scored by the
harmonic salience ``S(f0) = sum_k z_k`` (z_k: dB above the floor of the strongest peak
within tolerance of k f0). With a drone profile (its blade count known) the band holds
only the rotor comb: all n_harmonics score, plus half the shaft comb's salience, a shaft
line is promoted to its double when its odd harmonics are weak (up to twice) and guard
(ii) below keeps the track at 2, 1/2 or 1/3 of it (:func:`estimate_bpf`). Without a
profile (the generic band: a motor on a bench, an unknown drone) the comb rules that
follow apply; the salience then counts the first ``comb_low_harmonics`` (4). Physics: a
propeller's sound is a comb of its shaft rate whose levels fall with the harmonic number,
so its evidence is in the first few BPF harmonics, while the upper band is crowded with
motor and ESC lines (commutation whine at pole pairs x shaft rate, PWM lines at kHz). With
all 8 harmonics a high candidate (~1 kHz) collected such lines at 5-8 kHz in its +-1.2 %
windows (+-90 Hz at 7.7 kHz) and beat a 92 Hz comb (motor clips, 20 % throttle). Comb rule:
a candidate needs at least ``comb_min_lines`` (2) lines among those first harmonics: a lone
tone (whine, PWM line, a resonance), however strong, is not a rotor's comb; a window with
no comb gives no BPF (NaN) rather than the frequency of a tone.

Octave guards of the generic band: (i) ties go to the lowest f0, so a candidate with no line of its own (k = 1)
and no odd harmonic (only its double's comb) is replaced by its double; then the shaft
line (f_BPF / n, often strong) and its sub-comb: f0 is promoted to 2 f0, once (n = 2, the
octave), when the odd harmonics >= 3 of f0 carry less than ``odd_ratio`` of the power of
the even ones (a true fundamental has its 3rd, 5th ... harmonics; a shaft line does not)
*and* the double is itself a comb (>= ``comb_min_lines`` lines among its first harmonics)
or its line is stronger than f0's: a BPF line with a weaker first harmonic and its 3rd
lost in the noise is no evidence of a shaft comb. (ii) track continuity: a rotor's rpm
cannot jump by a factor between windows (inertia), but the estimate can jump between the
lines of one shaft comb: a candidate near 2, 1/2, 3, 1/3, 3/2 or 2/3 times the previous
BPF (3/2: a 2-blade BPF read as the 3rd shaft harmonic when that line is strong, an
ambiguity a profile's blade count removes and the generic range cannot) gives way to one
near the previous BPF when that one's salience is at least ``continuity_ratio`` of the
best (that one need not be a comb by itself: the track is the comb's evidence), and,
against a lower reading, only while the track's own line is the stronger of the two: the
BPF is the strongest line of its shaft comb (the blade-passing harmonics carry the loading
noise), so a stronger lower line is a fundamental the track has doubled, not a shaft line. Only full frequency windows set the track (the first, half-filled window has half
the resolution).

BPF (paper Sec. 4.1): the amplitude-weighted average of the fundamental and its
harmonics, ``f_BPF = sum_k a_k (f_k / k) / sum_k a_k`` (a_k: peak amplitude).

Families (one in hover/vertical motion, two in yaw/horizontal, paper Table 1). With a
window of T seconds the Hann main lobe is 4/T wide (80 Hz at 50 ms), so families dF apart
resolve only at harmonics k with k dF > ~2/T: harmonic k of the family is searched for
*two* peaks within ``+-min(max_split, 0.45/k)`` of k f0. A split is declared when at least
two harmonics show two peaks whose per-harmonic fundamentals agree (within
``split_tolerance_hz``) and are at least ``min_split_hz`` apart; each family's frequency is
then the amplitude-weighted mean over the split harmonics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft

from aim_mav.numeric import median_small
from aim_mav.records import BpfEstimate

__all__ = ["BpfConfig", "BpfAnalyzer", "bpf_spectrum", "estimate_bpf", "find_peaks", "fundamental_candidates",
           "harmonic_salience"]


@dataclass(frozen=True)
class BpfConfig:
    """Options of the BPF stage (frequencies in Hz).

    ``search_hz`` bounds the fundamental when no drone profile is given (generic: small
    drones to single motors). ``window_s``: frequency window; longer than the 50 ms DoA
    window gives finer resolution at a latency cost of (window_s - 0.05) / 2 seconds
    (the window centre lags the newest sample by window_s / 2).
    ``comb_low_harmonics``, ``comb_min_lines``: a candidate is scored on its first
    comb_low_harmonics harmonics and must show comb_min_lines of them (module docstring);
    ``max_promotions``: shaft-line promotions f0 -> 2 f0 per window.
    """

    search_hz: tuple[float, float] = (80.0, 1500.0)
    window_s: float = 0.1
    n_harmonics: int = 8
    max_freq_hz: float = 8000.0
    peak_snr_db: float = 8.0
    min_split_hz: float = 6.0
    max_split: float = 0.16
    split_tolerance_hz: float = 3.0
    split_min_level_db: float = -20.0
    split_snr_db: float = 10.0
    odd_ratio: float = 0.25
    continuity_ratio: float = 0.5
    pad_factor: int = 1
    comb_low_harmonics: int = 4
    comb_min_lines: int = 2
    max_promotions: int = 1


@dataclass(frozen=True)
class Peaks:
    """Spectral peaks: frequency (Hz, sub-bin), power, and dB above the noise floor."""

    freq_hz: np.ndarray
    power: np.ndarray
    snr_db: np.ndarray
    floor: np.ndarray         # noise floor per bin (power)
    bin_hz: float
    lobe_hz: float            # Hann main-lobe half-width 2 / T


def bpf_spectrum(
    x: np.ndarray, sample_rate_hz: float, *, pad_factor: int = 4, window: np.ndarray | None = None
) -> tuple[np.ndarray, float]:
    """Power spectrum of a DC-free Hann-windowed mono signal: ``(P, bin_hz)``, P in float64.

    A float32 signal (and window) is transformed in float32: its rounding noise lies
    ~140 dB below the strongest line, far under any noise floor a microphone reaches.
    """
    n = len(x)
    n_fft = sfft.next_fast_len(pad_factor * n, real=True)
    w = np.hanning(n + 2)[1:-1] if window is None or len(window) != n else window
    spec = sfft.rfft((x - x.mean()) * w, n_fft)
    p = np.square(np.abs(spec)).astype(float, copy=False)
    return p, sample_rate_hz / n_fft


def _floor(p: np.ndarray, bin_hz: float, lo_bin: int, hi_bin: int, *, padded: bool = True) -> np.ndarray:
    """Mean noise power: 30th percentile over blocks of ~100 Hz / 0.41, interpolated.

    For noise alone |X|^2 of independent bins is exponential (30th percentile = 0.357 of
    the mean); zero-padded Hann bins are correlated, and over ~20-bin blocks their 30th
    percentile is 0.41 of the mean (measured on white noise, 2x and 4x padding). The
    percentile ignores the few bins that hold tones.
    """
    width = max(8, int(round(100.0 / bin_hz)))
    n_blocks = max(1, (hi_bin - lo_bin) // width)
    blocks = p[lo_bin : lo_bin + n_blocks * width].reshape(n_blocks, width)
    kth = int(0.3 * (width - 1))
    vals = np.partition(blocks, kth, axis=1)[:, kth] / (0.41 if padded else 0.357)
    centres = lo_bin + width * (np.arange(n_blocks) + 0.5)
    floor = np.empty(len(p))
    a, b = max(0, lo_bin), min(len(p), lo_bin + n_blocks * width + width)
    floor[:a] = vals[0]
    floor[b:] = vals[-1]
    floor[a:b] = np.interp(np.arange(a, b), centres, vals)
    return np.maximum(floor, 1e-300)


_PM1 = np.array([-1, 0, 1])


def find_peaks(p: np.ndarray, bin_hz: float, n_window: int, *, lo_hz: float, hi_hz: float, snr_db: float) -> Peaks:
    """Local maxima of ``p`` in [lo_hz, hi_hz] at least ``snr_db`` above the floor."""
    lo = max(1, int(lo_hz / bin_hz))
    hi = min(len(p) - 2, int(hi_hz / bin_hz) + 1)
    padded = 2 * (len(p) - 1) >= 1.5 * n_window
    floor = _floor(p, bin_hz, max(1, lo // 2), min(len(p), hi + 2), padded=padded)
    seg = p[lo:hi]
    left, mid, right = p[lo - 1 : hi - 1], seg, p[lo + 1 : hi + 1]
    z = mid / floor[lo:hi]
    ok = (mid > left) & (mid >= right) & (z >= 10 ** (snr_db / 10))
    k = np.nonzero(ok)[0] + lo
    la, lb, lc = np.log(p[k[:, None] + _PM1] + 1e-300).T
    den = la - 2 * lb + lc
    delta = np.where(den < 0, 0.5 * (la - lc) / np.where(den < 0, den, -1.0), 0.0)
    delta = np.minimum(np.maximum(delta, -0.5), 0.5)
    power = np.exp(lb - 0.25 * (la - lc) * delta)
    return Peaks(
        freq_hz=(k + delta) * bin_hz,
        power=power,
        snr_db=10 * np.log10(power / floor[k]),
        floor=floor,
        bin_hz=bin_hz,
        lobe_hz=2.0 * (2 * (len(p) - 1) * bin_hz) / max(n_window, 1),
    )


def _tolerance_hz(peaks: Peaks, f_hz):
    """How far a peak may sit from a harmonic target and still match it: 0.35 of the main
    lobe's half-width, or 1.2 % of the target (rpm wander grows with the harmonic)."""
    return np.maximum(0.35 * peaks.lobe_hz, 0.012 * f_hz)


def fundamental_candidates(peaks_hz: np.ndarray, search_hz: tuple[float, float], n_harmonics: int) -> np.ndarray:
    """Candidate fundamentals ``f_peak / k`` (k = 1..n_harmonics) inside ``search_hz``."""
    cands = (np.asarray(peaks_hz)[:, None] / np.arange(1, n_harmonics + 1)[None, :]).ravel()
    return cands[(cands >= search_hz[0]) & (cands <= search_hz[1])]


def _harmonic_z(peaks: Peaks, f0: np.ndarray, n_harm: int, max_hz: float) -> np.ndarray:
    """z_k (dB above the floor of the strongest peak matching k f0, 0: none) [shape=(n_candidates, n_harm)]."""
    if len(peaks.freq_hz) == 0 or len(f0) == 0:
        return np.zeros((len(f0), n_harm))
    target = f0[:, None] * np.arange(1, n_harm + 1)[None, :]
    tol = _tolerance_hz(peaks, target)
    # peaks are in frequency order: each window is a run [first, last) of them
    first = np.searchsorted(peaks.freq_hz, target - tol, "left")
    last = np.searchsorted(peaks.freq_hz, target + tol, "right")
    z = np.zeros(target.shape)
    top = len(peaks.freq_hz) - 1
    for d in range(int((last - first).max())):
        i = first + d
        z = np.maximum(z, np.where(i < last, peaks.snr_db[np.minimum(i, top)], 0.0))
    return np.where(target <= max_hz, z, 0.0)


def harmonic_salience(peaks: Peaks, f0: np.ndarray, n_harm: int, max_hz: float) -> np.ndarray:
    """The harmonic salience S(f0) = sum_k z_k of many candidates at once [shape=(n_candidates,)]."""
    return _harmonic_z(peaks, f0, n_harm, max_hz).sum(axis=1)


def _line_power(peaks: Peaks, f: float) -> float:
    """Power of the strongest peak within the harmonic tolerance of f (0: none)."""
    m = np.abs(peaks.freq_hz - f) <= _tolerance_hz(peaks, f)
    return float(peaks.power[m].max()) if m.any() else 0.0


def _salience(peaks: Peaks, f0: float, n_harm: int, max_hz: float) -> tuple[float, np.ndarray, np.ndarray]:
    """S(f0) and, per harmonic k = 1..K, the matched peak index (-1: none) and its dB."""
    if len(peaks.freq_hz) == 0:
        return 0.0, np.full(n_harm, -1), np.zeros(n_harm)
    rows = np.arange(n_harm)
    target = (rows + 1.0) * f0
    tol = _tolerance_hz(peaks, target)
    cand = np.where(np.abs(peaks.freq_hz - target[:, None]) <= tol[:, None], peaks.snr_db, -np.inf)
    best = cand.argmax(axis=1)
    zb = cand[rows, best]
    has = (zb > -np.inf) & (target <= max_hz)
    z = np.where(has, zb, 0.0)
    return float(z.sum()), np.where(has, best, -1), z


def estimate_bpf(
    peaks: Peaks,
    *,
    search_hz: tuple[float, float],
    config: BpfConfig = BpfConfig(),
    previous_hz: float | None = None,
    n_blades: int | None = None,
) -> BpfEstimate:
    """One window's BPF estimate from its peaks (see the module docstring).

    With ``n_blades`` (from the drone profile) a candidate also scores half the salience
    of its shaft comb ``j f0 / n`` (j not a multiple of n): every rotor line is a
    harmonic of the shaft rate, and the BPF is its n-th harmonic, so the candidate that
    puts the strong odd shaft harmonics (e.g. 3 f_shaft on a 2-blade prop) on its comb wins
    over one of those lines taken as a BPF.

    Two policies for choosing the fundamental among the candidates. With a drone profile
    (``n_blades`` given) the search band is the profile's flight band, where the rotor
    comb is the only comb: all ``n_harmonics`` score and a shaft line is promoted to its
    double (up to twice) when its odd harmonics are weak. Without one (the generic band,
    e.g. a motor on a bench), motor whine and PWM lines compete: the comb rules of the
    module docstring apply (``comb_low_harmonics``, ``comb_min_lines``, ``max_promotions``).
    The profile policy is the one the tracker was tuned with; the comb rules moved the
    paper mode's raw per-window fixes from 3.6 to 5.7 m on the 10 m square, so they are kept
    to the generic band.
    """
    lo, hi = search_hz
    nh = config.n_harmonics
    if len(peaks.freq_hz) == 0:
        return BpfEstimate(float("nan"))
    strongest = np.argsort(peaks.snr_db)[: -9 : -1]
    cands = fundamental_candidates(peaks.freq_hz[strongest], search_hz, nh)
    if previous_hz is not None and lo <= previous_hz <= hi:
        cands = np.append(cands, previous_hz)
    if len(cands) == 0:
        return BpfEstimate(float("nan"))
    cands = np.sort(np.rint(cands * 10.0) / 10.0)  # to 0.1 Hz (repeats score alike; sorted: ties go to the lowest f0)
    memo: dict[float, tuple[float, np.ndarray, np.ndarray]] = {}

    def sal(f: float) -> tuple[float, np.ndarray, np.ndarray]:
        if f not in memo:
            memo[f] = _salience(peaks, f, nh, config.max_freq_hz)
        return memo[f]

    if n_blades is not None:
        f0 = _f0_profile(peaks, cands, hi=hi, config=config, previous_hz=previous_hz, n_blades=n_blades, sal=sal)
    else:
        f0 = _f0_generic(peaks, cands, hi=hi, config=config, previous_hz=previous_hz, sal=sal)
    if f0 is None:
        return BpfEstimate(float("nan"))
    s, idx, z = sal(f0)
    have = idx >= 0
    n_have = int(np.count_nonzero(have))
    if n_have == 0:
        return BpfEstimate(float("nan"))
    kk = np.arange(1, nh + 1)[have]
    matched = idx[have]
    amp = np.sqrt(peaks.power[matched])
    bpf = float(np.dot(amp, peaks.freq_hz[matched] / kk) / amp.sum())
    families = _split_families(peaks, bpf, config)
    quality = min(n_have / nh, 1.0) * min(max(float(z.max()) / 30.0, 0.0), 1.0)
    if families is None:
        lvl = 10 * math.log10(float(peaks.power[matched].sum()) + 1e-300)
        return BpfEstimate(bpf, (bpf,), (float(lvl),), quality)
    (fa, la), (fb, lb) = families
    bpf = float((fa * 10 ** (la / 20) + fb * 10 ** (lb / 20)) / (10 ** (la / 20) + 10 ** (lb / 20)))
    return BpfEstimate(bpf, (fa, fb), (la, lb), quality)


def _f0_profile(peaks: Peaks, cands: np.ndarray, *, hi: float, config: BpfConfig, previous_hz: float | None,
                n_blades: int, sal) -> float:
    """The fundamental in a drone profile's band: whole-comb salience, shaft-line promotion, continuity."""
    nh = config.n_harmonics
    if n_blades > 1:  # the BPF and the shaft combs in one pass (the BPF comb: its first nh columns)
        zk = _harmonic_z(peaks, np.concatenate([cands, cands / n_blades]), nh * n_blades, config.max_freq_hz)
        scores = zk[: len(cands), :nh].sum(axis=1)
        shaft = zk[len(cands):].sum(axis=1)
        scores = scores + 0.5 * (shaft - scores)  # shaft comb minus the BPF comb it contains
    else:
        scores = harmonic_salience(peaks, cands, nh, config.max_freq_hz)
    f0 = float(cands[int(np.argmax(scores))])
    # octave guard (i): promote a shaft line (no odd harmonics) to its double
    for _ in range(2):
        s, idx, z = sal(f0)
        pw = np.where(idx >= 0, peaks.power[np.maximum(idx, 0)], 0.0)
        odd = pw[2::2].sum()    # k = 3, 5, 7
        even = pw[1::2].sum()   # k = 2, 4, 6, 8
        if even > 0 and odd < config.odd_ratio * even and 2 * f0 <= hi * 1.02:
            f0 = 2 * f0
        else:
            break
    # octave guard (ii): continuity with the previous BPF
    if previous_hz is not None and np.isfinite(previous_hz):
        ratio = f0 / previous_hz
        if abs(ratio - 0.5) < 0.05 or abs(ratio - 2.0) < 0.1 or abs(ratio - 1 / 3) < 0.03:
            near = np.abs(cands / previous_hz - 1.0) < 0.06
            if near.any():
                j = np.nonzero(near)[0][np.argmax(scores[near])]
                if scores[j] >= config.continuity_ratio * sal(f0)[0]:
                    f0 = float(cands[j])
    return f0


def _f0_generic(peaks: Peaks, cands: np.ndarray, *, hi: float, config: BpfConfig, previous_hz: float | None,
                sal) -> float | None:
    """The fundamental by the comb rules (no profile, so no blade count): None when no candidate is a comb."""
    zk = _harmonic_z(peaks, cands, config.n_harmonics, config.max_freq_hz)
    scores = zk[:, : config.comb_low_harmonics].sum(axis=1)
    comb = (zk[:, : config.comb_low_harmonics] > 0).sum(axis=1) >= config.comb_min_lines
    if not comb.any():
        return None
    i = int(np.argmax(np.where(comb, scores, -np.inf)))
    f0 = float(cands[i])
    # octave guard (i): a candidate with no line of its own (k = 1) and no odd harmonic is
    # only a sub-harmonic of its double's comb; then promote a shaft line (no odd harmonics
    # >= 3) once to its double
    promoted = 0
    for _ in range(4):
        s, idx, z = sal(f0)
        pw = np.where(idx >= 0, peaks.power[np.maximum(idx, 0)], 0.0)
        odd = pw[2::2].sum()    # k = 3, 5, 7
        # their even neighbours (k -+ 1): a comb whose levels fall steeply has odd
        # harmonics as strong as its neighbours, and a shaft comb has none
        even = 0.5 * (pw[1:-1:2].sum() + pw[3::2].sum())
        if even <= 0 or 2 * f0 > hi * 1.02:
            break
        if pw[0] == 0 and odd == 0:
            f0 = 2 * f0
        elif (promoted < config.max_promotions and odd < config.odd_ratio * even
              and ((pw[1 : 2 * config.comb_low_harmonics : 2] > 0).sum() >= config.comb_min_lines or pw[1] > pw[0])):
            f0 = 2 * f0
            promoted += 1
        else:
            break
    # octave guard (ii): continuity with the previous BPF
    if previous_hz is not None and np.isfinite(previous_hz):
        ratio = f0 / previous_hz
        if min(abs(ratio * m - 1.0) for m in (2.0, 0.5, 3.0, 2.0 / 3.0, 1.5)) < 0.1:
            near = np.abs(cands / previous_hz - 1.0) < 0.06
            if near.any():
                j = np.nonzero(near)[0][np.argmax(scores[near])]
                best_s = float(sal(f0)[2][: config.comb_low_harmonics].sum())
                keep = scores[j] >= config.continuity_ratio * best_s
                if keep and ratio < 1.0:
                    # below the track: kept only while the track's own line is the stronger
                    # (the BPF is the strongest line of its shaft comb; a lower line stronger
                    # than the track's is a fundamental the track has doubled)
                    own, trk = _line_power(peaks, f0), _line_power(peaks, float(cands[j]))
                    keep = trk >= own
                if keep:
                    f0 = float(cands[j])
    return f0


def _split_pairs(peaks: Peaks, f0: float, config: BpfConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per harmonic with two strong peaks near k f0: their per-harmonic fundamentals and amplitudes.

    Harmonic k's window is ``|f - k f0| <= min(max_split, 0.45 / k) k f0``; its two strongest
    peaks count when the weaker is within ``split_min_level_db`` of the stronger, at least
    ``split_snr_db`` above the noise, and the two are resolved (>= the main-lobe half-width
    2/T and >= k min_split_hz apart). Returns (f_low/k, f_high/k, amp_low, amp_high) arrays.
    """
    empty = np.zeros(0)
    if len(peaks.freq_hz) < 2:
        return empty, empty, empty, empty
    kk = np.arange(1, config.n_harmonics + 1, dtype=float)
    kk = kk[kk * f0 <= config.max_freq_hz]
    half = np.minimum(config.max_split, 0.45 / kk) * kk * f0
    # most windows hold one family: no harmonic window (slightly widened, so that the
    # exact test below decides the edges) with two peaks in it, no split to look for
    first = np.searchsorted(peaks.freq_hz, kk * f0 - 1.000001 * half, "left")
    if not (np.searchsorted(peaks.freq_hz, kk * f0 + 1.000001 * half, "right") - first >= 2).any():
        return empty, empty, empty, empty
    inside = np.abs(peaks.freq_hz[None, :] - (kk * f0)[:, None]) <= half[:, None]
    pw = np.where(inside, peaks.power[None, :], 0.0)
    order = np.argsort(pw, axis=1)
    ia, ib = order[:, -1], order[:, -2]
    rows = np.arange(len(kk))
    pa, pb = pw[rows, ia], pw[rows, ib]
    fa, fb = peaks.freq_hz[ia], peaks.freq_hz[ib]
    ok = (pb > 0) & (pb >= pa * 10 ** (config.split_min_level_db / 10)) & (peaks.snr_db[ib] >= config.split_snr_db)
    ok &= np.abs(fa - fb) >= np.maximum(peaks.lobe_hz, kk * config.min_split_hz)
    lo_is_a = fa < fb
    f_lo = np.where(lo_is_a, fa, fb) / kk
    f_hi = np.where(lo_is_a, fb, fa) / kk
    a_lo = np.sqrt(np.where(lo_is_a, pa, pb))
    a_hi = np.sqrt(np.where(lo_is_a, pb, pa))
    return f_lo[ok], f_hi[ok], a_lo[ok], a_hi[ok]


def _split_families(peaks: Peaks, f0: float, config: BpfConfig) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """Two families near f0, or None (see the module docstring).

    Two passes: the first, centred on f0 (which may sit on one of the families), finds
    where the pair is; the second is centred on the pair's midpoint, so that the windows
    ``+-0.45 f0 / k``-wide around each harmonic hold both families up to k ~ 0.45 f0 / (dF/2).
    """
    lows, highs, wl, wh = _split_pairs(peaks, f0, config)
    if len(lows) == 0:
        return None
    mid = 0.5 * (np.dot(lows, wl) / wl.sum() + np.dot(highs, wh) / wh.sum())
    if abs(mid - f0) > 0.5:
        lows, highs, wl, wh = _split_pairs(peaks, float(mid), config)
    if len(lows) < 2:
        return None
    lows_a, highs_a, wl_a, wh_a = lows, highs, wl, wh
    med_l, med_h = median_small(lows_a), median_small(highs_a)
    agree = (np.abs(lows_a - med_l) <= config.split_tolerance_hz) & (np.abs(highs_a - med_h) <= config.split_tolerance_hz)
    if agree.sum() < 2:
        return None
    wl_g, wh_g = wl_a[agree], wh_a[agree]
    fa = float(np.dot(lows_a[agree], wl_g) / wl_g.sum())
    fb = float(np.dot(highs_a[agree], wh_g) / wh_g.sum())
    if fb - fa < config.min_split_hz:
        return None
    la = float(20 * np.log10(wl_g.sum() + 1e-300))
    lb = float(20 * np.log10(wh_g.sum() + 1e-300))
    return (fa, la), (fb, lb)


class BpfAnalyzer:
    """BPF per window with track continuity and an optional longer frequency window.

    Keeps the last ``window_s`` seconds of the mono input; each :meth:`update` appends a
    hop and estimates from the whole frequency window (so the estimate's centre lags the
    newest sample by window_s / 2: 25 ms for 50 ms, 100 ms for 200 ms).
    """

    def __init__(
        self,
        sample_rate_hz: float,
        *,
        search_hz: tuple[float, float] | None = None,
        n_blades: int | None = None,
        config: BpfConfig = BpfConfig(),
    ) -> None:
        self.fs = float(sample_rate_hz)
        self.n_blades = n_blades
        self.config = config
        self.search_hz = tuple(search_hz) if search_hz is not None else config.search_hz
        self.n_window = int(round(config.window_s * self.fs))
        self._buf = np.zeros(0, np.float32)
        self._prev: float | None = None
        self._prev_age = 0
        self.last_peaks: Peaks | None = None
        self.last_power: np.ndarray | None = None
        self._window = np.zeros(0)
        self.last_n = 0
        self.last_band: tuple[int, int] | None = None

    def reset(self) -> None:
        self._buf = np.zeros(0, np.float32)
        self._prev = None

    @property
    def previous_hz(self) -> float | None:
        """The last window's BPF (None: none lately)."""
        return self._prev

    def update(self, mono: np.ndarray) -> BpfEstimate:
        """Append ``mono`` (one hop or frame of samples) and estimate over the frequency window."""
        mono = np.asarray(mono)
        buf = np.concatenate([self._buf, mono if mono.dtype == np.float32 else mono.astype(float)])[-self.n_window :]
        self._buf = buf
        if len(buf) != len(self._window) or self._window.dtype != buf.dtype:
            self._window = np.hanning(len(buf) + 2)[1:-1].astype(buf.dtype)
        p, bin_hz = bpf_spectrum(buf, self.fs, pad_factor=self.config.pad_factor, window=self._window)
        self.last_power, self.last_n = p, len(buf)
        lo, hi = self.search_hz
        top_hz = min(self.config.max_freq_hz, 0.45 * self.fs, (self.config.n_harmonics + 0.5) * hi)
        peaks = find_peaks(p, bin_hz, len(buf), lo_hz=0.45 * lo, hi_hz=top_hz, snr_db=self.config.peak_snr_db)
        self.last_peaks = peaks
        self.last_band = (max(1, int(0.45 * lo / bin_hz)), int(top_hz / bin_hz))
        est = estimate_bpf(peaks, search_hz=self.search_hz, config=self.config, previous_hz=self._prev, n_blades=self.n_blades)
        if np.isfinite(est.bpf_hz) and len(buf) == self.n_window:
            self._prev, self._prev_age = est.bpf_hz, 0
        else:
            self._prev_age += 1
            if self._prev_age > 20:
                self._prev = None
        return est
