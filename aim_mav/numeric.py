"""Numerics on the short arrays of the per-window hot path, without numpy's per-call overhead.

np.median checks for NaNs and dispatches through np.percentile: tens of microseconds on a
dozen values, called several times per 50 ms window (BPF family split, DoA window level).
"""

from __future__ import annotations

import numpy as np

__all__ = ["median_small"]


def median_small(x: np.ndarray) -> float:
    """The median of a short 1-d array (nan when empty); NaNs are not looked for."""
    n = x.size
    if n == 0:
        return float("nan")
    s = np.sort(x)
    h = n // 2
    return float(s[h]) if n % 2 else 0.5 * float(s[h - 1] + s[h])
