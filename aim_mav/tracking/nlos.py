"""NLoS detection per array: the residual about the local DoA trend, backed by GCC quality and level.

Paper Sec. 5.2: a LoS DoA is smooth whether the drone moves or not, an NLoS DoA (a
diffracted or reflected path) is erratic. The paper thresholds the variance of the
smoothed azimuth; that also fires on a LoS drone that simply moves, so the default mode
thresholds the residual *about the local linear trend* instead
(``DoaWindowStats.resid_ratio``: ~1 for LoS, moving or not), in units of the expected DoA
noise. Supporting evidence lowers the threshold: a low mean GCC/DoA quality, or a level
drop of several dB below the array's recent LoS level (an obstacle shadows the direct path;
Maekawa's diffraction loss is ~5-20 dB).

``mode="paper"`` uses the paper's statistic (``spread_az_rad``: rms of the cleaned azimuth
about the window mean, as an angle) against ``paper_spread_rad``.

Hysteresis: ``enter_windows`` consecutive NLoS windows to enter, ``leave_windows``
consecutive LoS windows to leave.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from aim_mav.tracking.doa_window import DoaWindowStats

__all__ = ["NlosConfig", "NlosDetector"]


@dataclass(frozen=True)
class NlosConfig:
    window_s: float = 0.8              # = MotionConfig.window_s: one statistics pass per array
    resid_ratio_nlos: float = 2.6      # alone: erratic enough to be NLoS
    resid_ratio_support: float = 1.7   # with supporting evidence
    outlier_frac_nlos: float = 0.3
    low_quality: float = 0.5
    level_drop_db: float = 6.0
    enter_windows: int = 2
    leave_windows: int = 2
    paper_spread_rad: float = 0.05     # paper mode: ~3 deg rms of the smoothed azimuth ...
    paper_window_s: float = 0.5        # ... over this window (a moving DoA spreads in a longer one)


class NlosDetector:
    """One array's LoS/NLoS state; :meth:`update` once per window with that window's stats."""

    def __init__(self, config: NlosConfig = NlosConfig(), *, mode: Literal["aim", "paper"] = "aim") -> None:
        self.config = config
        self.mode = mode
        self.nlos = False
        self._run = 0
        self.los_level_db = float("nan")
        self.score = 0.0
        self._decided = False

    def evidence(self, st: DoaWindowStats) -> bool:
        """Does this window, alone, look NLoS?"""
        c = self.config
        if self.mode == "paper":
            return st.spread_az_rad > c.paper_spread_rad
        support = st.mean_quality < c.low_quality
        if np.isfinite(self.los_level_db) and np.isfinite(st.median_level_db):
            support |= st.median_level_db < self.los_level_db - c.level_drop_db
        self.score = st.resid_ratio
        if st.resid_ratio > c.resid_ratio_nlos or st.outlier_frac > c.outlier_frac_nlos:
            return True
        return bool(support and st.resid_ratio > c.resid_ratio_support)

    def update(self, st: DoaWindowStats | None) -> bool:
        """Returns True when the array is (now) judged NLoS. ``None`` (no DoA) keeps the state."""
        if st is None:
            return self.nlos
        ev = self.evidence(st)
        c = self.config
        if not self._decided:          # the first judged window sets the state directly
            self._decided = True
            self.nlos = ev
        if ev == self.nlos:
            self._run = 0
        else:
            self._run += 1
            if self._run >= (c.enter_windows if ev else c.leave_windows):
                self.nlos = ev
                self._run = 0
        if not self.nlos and not ev and np.isfinite(st.median_level_db):
            # slow running reference of the LoS level (tracks range changes)
            if np.isfinite(self.los_level_db):
                self.los_level_db += 0.2 * (st.median_level_db - self.los_level_db)
            else:
                self.los_level_db = st.median_level_db
        return self.nlos
