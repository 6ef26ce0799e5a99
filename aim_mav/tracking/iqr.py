"""Interquartile-range outlier removal (paper Sec. 5.2, Tukey's rule), linear and circular.

A sample x is an outlier when it lies outside ``[Q1 - k IQR, Q3 + k IQR]`` with
``IQR = Q3 - Q1`` over a sliding window (k = 1.5 is Tukey's fence). For an angle the
quartiles are taken of the deviations from the window's circular mean, wrapped to
(-pi, pi], so that a window straddling +-pi is handled (azimuth).

One implementation serves the whole tracker: :func:`iqr_inliers` flags, :func:`iqr_mean`
smooths (mean of the inliers), :func:`iqr_smooth_series` does both over a causal sliding
window (what the online tracker sees).
"""

from __future__ import annotations

import math

import numpy as np

from aim_mav.tracking.errors import TrackingError

__all__ = ["wrap_pi", "circular_mean", "iqr_inliers", "iqr_mean", "iqr_smooth_series"]


def wrap_pi(angle_rad: np.ndarray | float) -> np.ndarray | float:
    """Wrap angles to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(angle_rad, dtype=float), 2.0 * np.pi)


def circular_mean(angle_rad: np.ndarray) -> float:
    """atan2(mean sin, mean cos); nan for an empty input."""
    a = np.asarray(angle_rad, dtype=float)
    if a.size == 0:
        return float("nan")
    return float(np.arctan2(np.sin(a).mean(), np.cos(a).mean()))


def iqr_inliers(values: np.ndarray, *, k: float = 1.5, circular: bool = False, min_iqr: float = 0.0) -> np.ndarray:
    """Boolean mask of the samples inside Tukey's fences ``[Q1 - k IQR, Q3 + k IQR]``.

    ``circular=True`` treats ``values`` as angles in radians: the fences are applied to the
    wrapped deviations from the circular mean. NaN samples are never inliers. With fewer
    than 4 finite samples there are no quartiles worth the name and every finite sample is
    kept. ``min_iqr`` floors the IQR: quantised or censored data (an elevation clipped at the
    array plane) can have IQR = 0 and would otherwise reject every sample that moved.
    """
    x = np.asarray(values, dtype=float)
    finite = np.isfinite(x)
    nf = int(np.count_nonzero(finite))
    if nf < 4:
        return finite
    every = nf == x.size
    d = wrap_pi(x - circular_mean_sum(x if every else x[finite])) if circular else x
    if every:
        return tukey_inliers(d, k=k, min_iqr=min_iqr)
    lo, hi = tukey_fences(d[finite], k=k, min_iqr=min_iqr)
    with np.errstate(invalid="ignore"):
        return finite & (d >= lo) & (d <= hi)


def circular_mean_sum(angle_rad: np.ndarray) -> float:
    """``atan2(sum sin, sum cos)`` of finite angles: their circular mean (no empty check)."""
    return math.atan2(float(np.sin(angle_rad).sum()), float(np.cos(angle_rad).sum()))


def tukey_fences(d: np.ndarray, *, k: float = 1.5, min_iqr: float = 0.0) -> tuple[float, float]:
    """``(Q1 - k IQR, Q3 + k IQR)`` of finite samples, the IQR floored at ``min_iqr``."""
    q1, q3 = _quartiles(d)
    iqr = max(q3 - q1, min_iqr)
    return q1 - k * iqr, q3 + k * iqr


def tukey_inliers(d: np.ndarray, *, k: float = 1.5, min_iqr: float = 0.0) -> np.ndarray:
    """Mask of the finite samples ``d`` inside :func:`tukey_fences` (for an angle, ``d`` are the
    deviations already wrapped about the circular mean): :func:`iqr_inliers` without the
    NaN handling, for callers that have the deviations at hand."""
    lo, hi = tukey_fences(d, k=k, min_iqr=min_iqr)
    return (d >= lo) & (d <= hi)


def _quartiles(x: np.ndarray) -> tuple[float, float]:
    """Q1, Q3 with linear interpolation (numpy's default percentile method), finite input."""
    s = np.sort(x).tolist()     # (Python floats: the same arithmetic, without numpy scalars)
    n = len(s)
    out = []
    for q in (0.25, 0.75):
        pos = q * (n - 1)
        lo = int(pos)
        hi = min(lo + 1, n - 1)
        out.append(s[lo] + (s[hi] - s[lo]) * (pos - lo))
    return out[0], out[1]


def iqr_mean(values: np.ndarray, *, k: float = 1.5, circular: bool = False) -> float:
    """Mean of the IQR inliers (circular mean for angles); nan if nothing is finite."""
    x = np.asarray(values, dtype=float)
    keep = iqr_inliers(x, k=k, circular=circular)
    if not keep.any():
        return float("nan")
    return circular_mean(x[keep]) if circular else float(x[keep].mean())


def iqr_smooth_series(
    values: np.ndarray, window: int, *, k: float = 1.5, circular: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Causal sliding-window IQR smoothing.

    For each sample i the window is ``values[max(0, i - window + 1) : i + 1]``. Returns
    ``(smoothed, inlier)``: ``smoothed[i]`` is the mean of the window's inliers and
    ``inlier[i]`` says whether sample i itself passed the fences of its window.
    """
    if window < 1:
        raise TrackingError(f"iqr_smooth_series: {window=} must be >= 1")
    x = np.asarray(values, dtype=float)
    out = np.full(x.shape, np.nan)
    inl = np.zeros(x.shape, dtype=bool)
    for i in range(x.size):
        w = x[max(0, i - window + 1) : i + 1]
        keep = iqr_inliers(w, k=k, circular=circular)
        inl[i] = bool(keep[-1])
        if keep.any():
            out[i] = circular_mean(w[keep]) if circular else float(w[keep].mean())
    return out, inl
