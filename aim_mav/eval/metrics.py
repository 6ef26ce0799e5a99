"""Error metrics of a track against ground truth.

The paper reports the *mean 3-D localisation error* (Sec. 6): for each estimate,
``|p_est(t) - p_true(t)|`` with the truth interpolated at the estimate's time. Our
estimates are stamped at emission time, so truth is taken at that same time.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from aim_mav.formats import Truth
from aim_mav.records import MOTIONS

__all__ = ["ErrorStats", "position_errors_m", "estimate_errors_m", "error_stats", "motion_accuracy", "detection_scores",
           "ellipsoid_coverage", "settled_motion_mask"]

# Chi-square quantile, 3 degrees of freedom, 0.95: scipy.stats.chi2.ppf(0.95, 3), written out because
# importing scipy.stats costs `aim-mav track` half a second at start (a test checks the digits).
CHI2_3DOF_95 = 7.814727903251178


@dataclass(frozen=True)
class ErrorStats:
    n: int
    mean_m: float
    median_m: float
    p90_m: float
    max_m: float

    def row(self) -> str:
        return f"{self.mean_m:.2f} m (median {self.median_m:.2f}, p90 {self.p90_m:.2f}, n={self.n})"


def position_errors_m(t_s: np.ndarray, position_m: np.ndarray, truth: Truth) -> np.ndarray:
    """3-D error per estimate [shape=(n,)], truth interpolated at ``t_s``."""
    t = np.asarray(t_s, dtype=float)
    if t.size == 0:
        return np.zeros(0)
    return np.linalg.norm(np.asarray(position_m, dtype=float) - truth.position_at(t), axis=1)


def estimate_errors_m(estimates, truth: Truth) -> np.ndarray:
    """3-D error of each :class:`~aim_mav.records.Estimate` against truth at its (emission) time."""
    if not estimates:
        return np.zeros(0)
    t = np.array([e.t_s for e in estimates])
    return position_errors_m(t, np.array([e.position_m for e in estimates]), truth)


def error_stats(errors_m: np.ndarray) -> ErrorStats:
    e = np.asarray(errors_m, dtype=float)
    e = e[np.isfinite(e)]
    if e.size == 0:
        nan = float("nan")
        return ErrorStats(0, nan, nan, nan, nan)
    return ErrorStats(int(e.size), float(e.mean()), float(np.median(e)), float(np.percentile(e, 90)), float(e.max()))


def motion_accuracy(predicted: Sequence[str], true: Sequence[str], mask: np.ndarray | None = None) -> float:
    """Fraction of frames whose motion class equals the truth (optionally on ``mask`` only)."""
    p = np.asarray(predicted)
    t = np.asarray(true)
    if p.shape != t.shape:
        raise ValueError(f"{p.shape=} must equal {t.shape=}")
    bad = sorted(set(np.unique(p)) - set(MOTIONS))
    if bad:
        raise ValueError(f"unknown motion classes {bad}")
    m = np.ones(p.shape, bool) if mask is None else np.asarray(mask, bool)
    return float(np.mean(p[m] == t[m])) if m.any() else float("nan")


def settled_motion_mask(truth: Truth, t_s: np.ndarray, *, min_speed_m_s: float = 0.1) -> np.ndarray:
    """Frames whose truth label shows in the drone's motion: a hover or yaw, or a move at
    ``min_speed_m_s`` or faster.

    A planned move is labelled from its first sample, but the drone starts and stops it
    smoothly: the squares' legs cover 1.5 cm in their first 0.5 s, and 8 % of their frames
    are labelled moving at under 0.1 m/s, a motion no DoA or BPF at metres' range can tell
    from a hover. The motion accuracy on this mask says how the classifier does where the
    motion can be observed; the accuracy over every LoS frame stays the figure asked for.
    """
    t = np.asarray(t_s, dtype=float)
    speed_t = np.linalg.norm(np.gradient(truth.position_m, truth.t_s, axis=0), axis=1) if len(truth.t_s) > 1 else \
        np.zeros(len(truth.t_s))
    speed = np.interp(t, truth.t_s, speed_t)
    label = np.asarray(truth.motion_at(t))
    return (label == "hover") | (label == "yaw") | (speed >= min_speed_m_s)


def detection_scores(predicted: np.ndarray, true: np.ndarray) -> tuple[float, float]:
    """(precision, recall) of a boolean detector (here: NLoS) against the truth."""
    p = np.asarray(predicted, bool)
    t = np.asarray(true, bool)
    tp = float(np.sum(p & t))
    precision = tp / float(p.sum()) if p.any() else float("nan")
    recall = tp / float(t.sum()) if t.any() else float("nan")
    return precision, recall


def ellipsoid_coverage(estimates, truth: Truth) -> float:
    """Share of the estimates not reported lost whose 3-D error lies inside their own 95 %
    position ellipsoid (``e^T P^-1 e <= chi2_3(0.95)``, P the estimate's position covariance).

    About 0.95 when the reported covariance is honest; far below when the track claims more
    than it knows, which is what an autopilot's EKF would be fed. NaN without such estimates.
    """
    kept = [e for e in estimates if e.status != "lost"]
    if not kept:
        return float("nan")
    t = np.array([e.t_s for e in kept])
    err = np.array([e.position_m for e in kept], dtype=float) - truth.position_at(t)
    cov = np.array([np.asarray(e.covariance, dtype=float)[:3, :3] for e in kept])
    inside = np.zeros(len(kept), bool)
    for i, (d, c) in enumerate(zip(err, cov)):
        try:
            inside[i] = float(d @ np.linalg.solve(c, d)) <= CHI2_3DOF_95
        except np.linalg.LinAlgError:   # a singular covariance claims exactness: never honest
            inside[i] = False
    return float(inside.mean())
