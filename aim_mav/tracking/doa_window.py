"""Per-array DoA history and the window statistics motion and NLoS decisions share.

Each array keeps its last few seconds of DoAs (array frame), DoA quality, GCC sharpness
and level. Over a trailing window the samples are cleaned by the IQR rule (circular for
azimuth, :mod:`aim_mav.tracking.iqr`), expressed as small angles in the tangent plane at
the window's mean direction (across azimuth, along elevation; see ``geometry.py``), each
axis divided by its expected noise (planar array: ``sigma_xy`` across azimuth,
``sigma_xy / sin(el)`` along elevation), and a straight line in time is fitted:

* ``rate_rad_s``: angular rate of the fitted trend (how fast the DoA moves);
* ``chi2_rate``: sum over both axes of (slope / standard error)^2 -- large when the DoA
  moves significantly (Table 1 "unstable");
* ``resid_ratio``: rms of the residual about the trend in units of the expected noise --
  ~1 for a clean LoS DoA, moving or not (a moving LoS DoA is smooth), large when erratic
  (NLoS, paper Sec. 5.2 / Fig. 10);
* ``spread_rad``: rms angle of the cleaned samples about the window mean;
  ``spread_az_rad`` the same across azimuth only (the paper's "variance of the smoothed
  azimuth", used in its mode);
* ``outlier_frac``: share of samples the IQR rule removed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aim_mav.tracking.geometry import az_el_from_unit, tangent_basis, unit_from_az_el
from aim_mav.tracking.iqr import circular_mean, iqr_inliers

__all__ = ["DoaWindowStats", "DoaHistory"]


@dataclass(frozen=True)
class DoaWindowStats:
    n: int
    rate_rad_s: float
    chi2_rate: float
    resid_ratio: float
    spread_rad: float
    spread_az_rad: float
    outlier_frac: float
    mean_quality: float
    mean_sharpness: float
    median_level_db: float
    smoothed_unit: np.ndarray   # IQR-smoothed direction (array frame) at the window's end


class DoaHistory:
    """Ring buffer of one array's DoAs (array frame unit vectors) with their figures of merit."""

    def __init__(self, capacity: int = 64) -> None:
        self.cap = capacity
        self.t = np.full(capacity, np.nan)
        self.u = np.full((capacity, 3), np.nan)
        self.q = np.zeros(capacity)
        self.sharp = np.full(capacity, np.nan)
        self.level = np.full(capacity, np.nan)
        self.n = 0
        self.i = 0

    def push(self, t_s: float, u_array: np.ndarray | None, quality: float, sharpness: float, level_db: float) -> None:
        k = self.i
        self.t[k] = t_s
        self.u[k] = u_array if u_array is not None else np.nan
        self.q[k] = quality if np.isfinite(quality) else 0.0
        self.sharp[k] = sharpness
        self.level[k] = level_db
        self.i = (k + 1) % self.cap
        self.n = min(self.n + 1, self.cap)

    def last(self, window_s: float, t_now_s: float) -> np.ndarray:
        """Indices (chronological) of the valid samples with t > t_now - window."""
        if self.n == 0:
            return np.zeros(0, dtype=int)
        idx = (self.i - 1 - np.arange(self.n)) % self.cap
        idx = idx[::-1]
        t = self.t[idx]
        ok = (t > t_now_s - window_s - 1e-9) & np.isfinite(self.u[idx, 0])
        return idx[ok]

    def stats(self, window_s: float, t_now_s: float, sigma_xy: float, *, iqr_k: float = 1.5,
              min_samples: int = 5) -> DoaWindowStats | None:
        idx = self.last(window_s, t_now_s)
        if idx.size < min_samples:
            return None
        u = self.u[idx]
        t = self.t[idx]
        az, el = az_el_from_unit(u)
        sin_el0 = max(float(np.median(np.sin(el))), 0.1)
        cos_el0 = max(float(np.median(np.cos(el))), 0.1)
        keep = iqr_inliers(az, k=iqr_k, circular=True, min_iqr=1.35 * sigma_xy / cos_el0) & iqr_inliers(
            el, k=iqr_k, min_iqr=1.35 * sigma_xy / sin_el0)
        if keep.sum() < max(3, min_samples // 2):
            keep = np.ones_like(keep)
        uk, tk = u[keep], t[keep]
        m = uk.mean(0)
        m /= np.linalg.norm(m)
        e_az, e_el = tangent_basis(m)
        x = np.stack([uk @ e_az, uk @ e_el], axis=1)           # small angles, rad
        sin_el = max(abs(float(m[2])), 0.1)
        sig = np.array([sigma_xy, sigma_xy / sin_el])
        tc = tk - tk.mean()
        stt = float((tc**2).sum())
        xm = x.mean(0)
        if stt > 0:
            slope = (tc[:, None] * (x - xm)).sum(0) / stt
        else:
            slope = np.zeros(2)
        resid = x - xm - tc[:, None] * slope
        nk = x.shape[0]
        dof = max(nk - 2, 1)
        resid_rms = np.sqrt((resid**2).sum(0) / dof)
        resid_ratio = float(np.sqrt(np.mean((resid_rms / sig) ** 2)))
        noise = np.maximum(sig, resid_rms)
        se = noise / np.sqrt(stt) if stt > 0 else np.full(2, np.inf)
        chi2 = float(((slope / se) ** 2).sum())
        spread = float(np.sqrt(((x - xm) ** 2).sum(1).mean()))
        spread_az = float(np.sqrt(((x[:, 0] - xm[0]) ** 2).mean()))
        # IQR-smoothed direction at the end of the window: mean of the last few inliers
        tail = max(3, min(7, nk))
        az_s = circular_mean(az[keep][-tail:])
        el_s = float(np.mean(el[keep][-tail:]))
        lev = self.level[idx]
        lev = lev[np.isfinite(lev)]
        sh = self.sharp[idx]
        sh = sh[np.isfinite(sh)]
        return DoaWindowStats(
            n=int(nk),
            rate_rad_s=float(np.linalg.norm(slope)),
            chi2_rate=chi2,
            resid_ratio=resid_ratio,
            spread_rad=spread,
            spread_az_rad=spread_az,
            outlier_frac=float(1.0 - keep.mean()),
            mean_quality=float(self.q[idx].mean()),
            mean_sharpness=float(sh.mean()) if sh.size else float("nan"),
            median_level_db=float(np.median(lev)) if lev.size else float("nan"),
            smoothed_unit=unit_from_az_el(az_s, el_s),
        )

    def is_inlier(self, u_array: np.ndarray, window_s: float, t_now_s: float, sigma_xy: float, *,
                  k: float = 3.0) -> bool:
        """Is a new DoA inside the IQR fences (widened by ``k``) of the recent window?"""
        idx = self.last(window_s, t_now_s)
        if idx.size < 5:
            return True
        az, el = az_el_from_unit(np.vstack([self.u[idx], u_array[None, :]]))
        s_el = max(float(np.median(np.sin(el))), 0.1)
        c_el = max(float(np.median(np.cos(el))), 0.1)
        return bool(iqr_inliers(az, k=k, circular=True, min_iqr=1.35 * sigma_xy / c_el)[-1]
                    and iqr_inliers(el, k=k, min_iqr=1.35 * sigma_xy / s_el)[-1])
