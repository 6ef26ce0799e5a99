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
* ``rate_az_rad_s, chi2_az`` / ``rate_el_rad_s, chi2_el``: the same per axis (a climb or
  descent moves only the elevation; a horizontal leg moves the azimuth unless it is flown
  along the line of sight);
* ``spread_rad``: rms angle of the cleaned samples about the window mean;
  ``spread_az_rad`` the same across azimuth only (the paper's "variance of the smoothed
  azimuth", used in its mode);
* ``outlier_frac``: share of samples the IQR rule removed.
"""

from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np

from aim_mav.numeric import median_small
from aim_mav.tracking.geometry import tangent_basis
from aim_mav.tracking.iqr import circular_mean_sum, tukey_inliers, wrap_pi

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
    rate_az_rad_s: float = 0.0  # |trend| across azimuth (arc rate, rad/s)
    chi2_az: float = 0.0        # (slope / se)^2 across azimuth alone
    rate_el_rad_s: float = 0.0  # |trend| along elevation
    chi2_el: float = 0.0


class DoaHistory:
    """Ring buffer of one array's DoAs (array frame unit vectors) with their figures of merit."""

    def __init__(self, capacity: int = 64) -> None:
        self.cap = capacity
        self.t = np.full(capacity, np.nan)      # time of each DoA; nan for a sample without one
        self.u = np.full((capacity, 3), np.nan)
        self.az = np.full(capacity, np.nan)     # azimuth and elevation of u, once per sample
        self.el = np.full(capacity, np.nan)
        self.q = np.zeros(capacity)
        self.sharp = np.full(capacity, np.nan)
        self.level = np.full(capacity, np.nan)
        self.fences: tuple | None = None
        self.n = 0
        self.i = 0
        self._orders: dict[tuple[int, int], np.ndarray] = {}   # (i, n) -> ring indices, oldest first

    def push(self, t_s: float, u_array: np.ndarray | None, quality: float, sharpness: float, level_db: float) -> None:
        k = self.i
        self.t[k] = t_s if u_array is not None else np.nan
        self.u[k] = u_array if u_array is not None else np.nan
        if u_array is not None:
            self.az[k] = math.atan2(float(u_array[1]), float(u_array[0]))
            self.el[k] = math.asin(max(-1.0, min(1.0, float(u_array[2]))))
        else:
            self.az[k] = self.el[k] = np.nan
        self.q[k] = quality if np.isfinite(quality) else 0.0
        self.sharp[k] = sharpness
        self.level[k] = level_db
        self.i = (k + 1) % self.cap
        self.n = min(self.n + 1, self.cap)

    def last(self, window_s: float, t_now_s: float) -> np.ndarray:
        """Indices (chronological) of the valid samples with t > t_now - window."""
        n = self.n
        if n == 0:
            return np.zeros(0, dtype=int)
        idx = self._orders.get((self.i, n))
        if idx is None:
            idx = self._orders[(self.i, n)] = (self.i - n + np.arange(n)) % self.cap
        return idx[self.t[idx] > t_now_s - window_s - 1e-9]      # (nan: no DoA, never inside)

    def stats(self, window_s: float, t_now_s: float, sigma_xy: float, *, iqr_k: float = 1.5,
              min_samples: int = 5) -> DoaWindowStats | None:
        idx = self.last(window_s, t_now_s)
        nk0 = idx.size
        if nk0 < min_samples:
            self.fences = None
            return None
        u = self.u[idx]
        t = self.t[idx]
        az = self.az[idx]
        el = self.el[idx]
        sin_el0 = max(float(np.abs(u[:, 2]).sum()) / nk0, 0.1)
        cos_el0 = max(math.sqrt(1.0 - min(sin_el0, 1.0) ** 2), 0.1)
        min_az, min_el = 1.35 * sigma_xy / cos_el0, 1.35 * sigma_xy / sin_el0
        # (the samples are finite: iqr_inliers' NaN handling is not needed)
        ref_az = circular_mean_sum(az)
        daz = wrap_pi(az - ref_az)
        keep = tukey_inliers(daz, k=iqr_k, min_iqr=min_az) & tukey_inliers(el, k=iqr_k, min_iqr=min_el)
        n_keep = int(np.count_nonzero(keep))
        if n_keep < max(3, min_samples // 2):
            keep[:] = True
            n_keep = nk0
        if n_keep < nk0:
            # the fences and the trends are of the inliers (their own circular mean)
            az, el, u, t = az[keep], el[keep], u[keep], t[keep]
            ref_az = circular_mean_sum(az)
            daz = wrap_pi(az - ref_az)
        # fences for the next sample (widened x2), used by is_inlier
        dl, el_l = daz.tolist(), el.tolist()
        self.fences = (ref_az, min(dl), max(dl), min(el_l), max(el_l), min_az, min_el)
        uk, tk = u, t
        m = uk.sum(0)
        m /= math.sqrt(float(m.dot(m)))
        e_az, e_el = tangent_basis(m)
        x = np.empty((uk.shape[0], 2))                       # small angles, rad
        x[:, 0] = uk @ e_az
        x[:, 1] = uk @ e_el
        sin_el = max(abs(float(m[2])), 0.1)
        sig0, sig1 = sigma_xy, sigma_xy / sin_el      # expected noise across azimuth, along elevation
        nk = x.shape[0]
        tc = tk - float(tk.sum()) / nk
        stt = float(tc @ tc)
        xm = x.sum(0) / nk
        xc = x - xm
        slope = (tc @ xc) / stt if stt > 0 else np.zeros(2)
        resid = xc - tc[:, None] * slope
        dof = max(nk - 2, 1)
        # (the per-axis figures below as Python floats: the same IEEE operations)
        rms0, rms1 = np.sqrt((resid * resid).sum(0) / dof).tolist()
        sl0, sl1 = slope.tolist()
        r0, r1 = rms0 / sig0, rms1 / sig1
        resid_ratio = math.sqrt((r0 * r0 + r1 * r1) / 2.0)
        chi2 = 0.0
        if stt > 0:
            # (slope / se)^2 summed, se = max(expected noise, residual rms) / sqrt(stt)
            c0, c1 = sl0 / (max(sig0, rms0) / math.sqrt(stt)), sl1 / (max(sig1, rms1) / math.sqrt(stt))
            chi2 = c0 * c0 + c1 * c1
        xc2 = xc * xc
        spread = math.sqrt(float(xc2.sum(1).sum()) / nk)
        spread_az = math.sqrt(float(xc2[:, 0].sum()) / nk)
        # IQR-smoothed direction at the end of the window: mean of the last few inliers
        tail = max(3, min(7, nk))
        ut = uk[-tail:].sum(0)
        lev = self.level[idx]
        lev = lev[np.isfinite(lev)]
        sh = self.sharp[idx]
        sh = sh[np.isfinite(sh)]
        nq = float(idx.size)
        # azimuth trend fitted on the azimuth itself (robust to an elevation that jumps between
        # the direct path and a reflection, which would tilt the tangent plane)
        cos_m = math.sqrt(max(1.0 - float(m[2]) ** 2, 0.0))
        a_c = daz - float(daz.sum()) / nk
        sl_az = float(tc @ a_c) / stt if stt > 0 else 0.0
        r_az = a_c - tc * sl_az
        # against the window's own scatter (the real azimuth is ~3-5x quieter than sigma_xy on
        # renders), floored at 0.15 sigma_xy
        n_az = max(math.sqrt(float(r_az @ r_az) / dof), 0.15 * sigma_xy / max(cos_m, 0.1))
        se_az = n_az / math.sqrt(stt) if stt > 0 else float("inf")
        return DoaWindowStats(
            n=int(nk),
            rate_rad_s=math.hypot(sl0, sl1),
            chi2_rate=chi2,
            resid_ratio=resid_ratio,
            spread_rad=spread,
            spread_az_rad=spread_az,
            outlier_frac=float(1.0 - nk / nk0),
            mean_quality=float(self.q[idx].sum()) / nq,
            mean_sharpness=float(sh.sum()) / sh.size if sh.size else float("nan"),
            median_level_db=median_small(lev),
            smoothed_unit=ut / math.sqrt(float(ut.dot(ut))),
            rate_az_rad_s=float(abs(sl_az) * cos_m),
            chi2_az=float((sl_az / se_az) ** 2),
            rate_el_rad_s=abs(sl1),
            # elevation trend against the window's OWN residual scatter (floored at 0.3 deg):
            # the planar-array model sigma_xy / sin(el) is far too pessimistic near the plane
            chi2_el=stt * (sl1 / max(rms1, 0.005)) ** 2 if stt > 0 else 0.0,
        )

    def is_inlier(self, u_array: np.ndarray, *, widen: float = 2.0) -> bool:
        """Is a new DoA inside the fences of the last window (``stats``), widened by ``widen``
        times the window's inlier range (floored by the expected noise)?  True while there
        is no window yet."""
        f = self.fences
        if f is None:
            return True
        ref_az, dmin, dmax, emin, emax, min_az, min_el = f
        az = math.atan2(float(u_array[1]), float(u_array[0]))
        el = math.asin(max(-1.0, min(1.0, float(u_array[2]))))
        d = math.pi - (math.pi - (az - ref_az)) % (2.0 * math.pi)      # wrap_pi of one float
        span_az = max(dmax - dmin, 2.0 * min_az)
        span_el = max(emax - emin, 2.0 * min_el)
        return (dmin - widen * span_az <= d <= dmax + widen * span_az) and (
            emin - widen * span_el <= el <= emax + widen * span_el)
