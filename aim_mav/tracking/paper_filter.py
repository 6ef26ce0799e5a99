"""The paper's filter (Algorithm 1), for ``mode="paper"`` and the ablation of Fig. 17.

State ``A = [x, y, z]`` (site frame), a linear Kalman filter
(:class:`filterpy.kalman.KalmanFilter`, F = H = I). Our reading of Algorithm 1, line by line:

1. ``A_0`` from the first fix (the tracker's acquisition: take-off aid, triangulation, eq. 6).
3. Predict: ``A^- = A + u`` with the dead-reckoned displacement of the dynamics as the
   control input (horizontal: speed from eq. 3 integrated along the current heading
   hypothesis; vertical: v_z from eq. 4 integrated), ``Q = q dt I``.
4. Motion from Table 1 (pure Table 1 with hysteresis in this mode; no thrust hint).
5. Coordinates from the dynamics: ``S_t = c + R (h_t q_t)`` per LoS array, h_t from eq. 5
   (horizontal: distance flown over tau from the acoustic speed), eq. 6 (vertical: climb
   over tau from the acoustic a_z) or the current estimate (hover, yaw), with the
   variance of :mod:`~aim_mav.tracking.height`; several LoS arrays are combined in
   information form (with three rays or more, a height taken from the current estimate
   counts as known to a metre only, so that the rays' intersection, not the state, fixes it).
6-7. NLoS when the variance of the smoothed azimuth exceeds the threshold
   (``NlosDetector(mode="paper")``): the DoA is discarded. Fusing the dead-reckoned
   coordinate with a prediction made of the same dead reckoning would only shrink P without
   information, so in NLoS the update is skipped and the prediction is the output.
8-10. Yaw: the yaw angle magnitude from eq. 1 (:class:`~aim_mav.tracking.dynamics.YawIntegrator`)
   has an unknown sign, so at the end of a yaw every heading hypothesis h is replaced by
   h + dpsi and h - dpsi (at most ``max_hypotheses``), each with its own filter, tracked on.
13-15. When a LoS coordinate arrives and the hypotheses have drifted apart, the one that
   explains it best (Mahalanobis distance) wins; if it is not the one reported so far,
   the output jumps (the tracker increments ``reset_counter``). In LoS horizontal flight
   the heading is re-measured from the track itself.
16-17. Fuse and output.

The heading is the direction of horizontal travel; the paper's drone flies forward, so a
yaw turns the travel direction by the yaw angle. Velocity output: the dead-reckoned one.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from aim_mav.config import DroneProfile
from aim_mav.tracking._filterpy import KalmanFilter  # filterpy's, without scipy.stats
from aim_mav.tracking.geometry import ArrayPose
from aim_mav.tracking.height import height_horizontal, height_vertical, q_covariance

__all__ = ["PaperFilter"]


@dataclass
class _Hyp:
    kf: KalmanFilter
    heading_rad: float | None


def _kf(p: np.ndarray, cov: np.ndarray) -> KalmanFilter:
    kf = KalmanFilter(dim_x=3, dim_z=3)
    kf.x = np.asarray(p, dtype=float).reshape(3, 1)
    kf.P = np.asarray(cov, dtype=float).copy()
    kf.F = np.eye(3)
    kf.H = np.eye(3)
    kf.B = np.eye(3)
    return kf


class PaperFilter:
    """Algorithm 1 (see the module docstring)."""

    def __init__(self, p0: np.ndarray, cov0: np.ndarray, t_s: float, drone: DroneProfile, cfg, *,
                 tau_s: float = 0.5, max_hypotheses: int = 8, poses: list[ArrayPose] | None = None,
                 h_min_m: float = 0.10) -> None:
        # the arrays hear only their open side: the state is kept at least ``h_min_m`` in
        # front of every array's plane (a drone taking off from the floor starts at or
        # just below the floor arrays' plane, where eq. 5/6 and S = c + R h q are undefined)
        self.poses = list(poses or [])
        self.h_min_m = float(h_min_m)
        self.eq_rel_sigma = 0.6   # floor of one window's eq. 5/6 sigma, relative to h
        self.h_cached_min_m = 0.3  # below this cached height only eq. 5/6 or the elevation place the drone
        self.eq_gate = 3.0         # eq. 5/6 gate against the cached height, in sigmas
        # with this many LoS rays or more, the cached height is weighed as known to a metre
        # (see _coordinates), not to the filter's own sigma
        self.cached_multi_rays = 3
        self.cached_multi_sigma_m = 1.0
        self.hyps = [_Hyp(_kf(p0, cov0), None)]
        self.best = 0
        self.t_s = float(t_s)
        self.drone = drone
        self.cfg = cfg
        self.tau_s = tau_s
        self.max_hyp = max_hypotheses
        self.vz = 0.0
        self.z_dyn = 0.0        # integrated climb (for eq. 6)
        self.s_dyn = 0.0        # integrated horizontal path length (for eq. 5)
        self._hist: dict[str, deque] = {}
        self._leg_start: np.ndarray | None = None
        self._prev_motion = "hover"
        self._velocity = np.zeros(3)

    # ------------------------------------------------------------------ output
    @property
    def position(self) -> np.ndarray:
        return self.hyps[self.best].kf.x[:, 0]

    @property
    def P(self) -> np.ndarray:
        return self.hyps[self.best].kf.P

    @property
    def velocity(self) -> np.ndarray:
        return self._velocity

    # ------------------------------------------------------------------ step
    def step(self, t_e: float, *, motion: str, heard: bool, a_z_m_s2: float, speed_m_s: float, accel_m_s2: float,
             yaw_abs_rad: float, los: list[tuple[ArrayPose, np.ndarray, float]], c_m_s: float, t_h: float,
             use_kalman: bool = True) -> bool:
        """One window of Algorithm 1; ``use_kalman=False`` (Fig. 17 ablation) outputs the
        per-window coordinate S_t itself instead of fusing it with the prediction."""
        dt = max(float(t_e) - self.t_s, 0.0)
        self.t_s = float(t_e)
        # --- end of a yaw: branch the heading hypotheses (lines 8-10)
        if self._prev_motion == "yaw" and motion != "yaw" and yaw_abs_rad > math.radians(10.0):
            new = []
            for h in self.hyps:
                if h.heading_rad is None:
                    new.append(h)
                    continue
                for sgn in (1.0, -1.0):
                    kf = _kf(h.kf.x[:, 0], h.kf.P)
                    new.append(_Hyp(kf, h.heading_rad + sgn * yaw_abs_rad))
            keep = new[: self.max_hyp]
            best_pos = self.position.copy()
            self.hyps = keep
            self.best = int(np.argmin([np.linalg.norm(h.kf.x[:, 0] - best_pos) for h in keep]))
        self._prev_motion = motion
        # --- dead reckoning (line 3)
        if motion == "vertical":
            self.vz += a_z_m_s2 * dt
        else:
            self.vz = 0.0
        self.z_dyn += self.vz * dt
        sp = speed_m_s if motion == "horizontal" else 0.0
        self.s_dyn += sp * dt
        q = {"hover": 0.02, "yaw": 0.02, "vertical": 0.1, "horizontal": 1.5}[motion] * max(dt, 1e-3)
        # the paper's drone moves along one axis at a time (Table 1): outside a vertical
        # flight the height is held, so its process noise stays that of a hover (otherwise a
        # biased acoustic speed slides the state down the DoA ray and the height drains away)
        qm = np.eye(3) * q
        los_up = motion == "vertical" and any(u_[2] >= 0.02 for _p, u_, _s in los)
        if motion != "vertical":
            qm[2, 2] = 0.002 * max(dt, 1e-3)
        for h in self.hyps:
            u = np.zeros((3, 1))
            if motion == "horizontal" and h.heading_rad is not None:
                u[:2, 0] = sp * dt * np.array([math.cos(h.heading_rad), math.sin(h.heading_rad)])
            # in LoS the climb comes from the elevation (see _coordinates): the acoustic climb
            # estimate, whose sign is unreliable on real renders, only dead-reckons blind
            u[2, 0] = 0.0 if los_up else self.vz * dt
            h.kf.predict(u=u, Q=qm)
        self._clamp_open_side()
        hd = self.hyps[self.best].heading_rad
        self._velocity = np.array([sp * math.cos(hd) if hd is not None else 0.0,
                                   sp * math.sin(hd) if hd is not None else 0.0, self.vz])
        # --- coordinates from the dynamics in LoS (lines 5, 13-14)
        swapped = False
        meas = self._coordinates(t_h, motion, los)
        for pose, u, _s in los:
            self._hist.setdefault(pose.id, deque(maxlen=64)).append((t_h, u, self.z_dyn, self.s_dyn))
        if meas is not None:
            z, rr = meas
            if len(self.hyps) > 1:
                spread = max(np.linalg.norm(h.kf.x[:, 0] - self.position) for h in self.hyps)
                if spread > 0.5 or motion == "horizontal":
                    d2 = [float((z - h.kf.x[:, 0]) @ np.linalg.solve(h.kf.P + rr, z - h.kf.x[:, 0])) for h in self.hyps]
                    k = int(np.argmin(d2))
                    swapped = k != self.best
                    self.hyps = [self.hyps[k]]
                    self.best = 0
            for h in self.hyps:
                if use_kalman:
                    h.kf.update(z.reshape(3, 1), R=rr)
                else:
                    h.kf.x = z.reshape(3, 1).copy()
                    h.kf.P = np.asarray(rr, dtype=float).copy()
            self._clamp_open_side()
        # --- heading from the LoS track in horizontal flight: the direction from where this
        # LoS stretch of the leg began to here
        if motion == "horizontal" and meas is not None:
            if self._leg_start is None:
                self._leg_start = self.position.copy()
            d = self.position - self._leg_start
            if math.hypot(d[0], d[1]) > 1.0:
                hd = math.atan2(d[1], d[0])
                for h in self.hyps:
                    h.heading_rad = hd
        else:
            self._leg_start = None
        return swapped

    def _coordinates(self, t_h: float, motion: str, los) -> tuple[np.ndarray, np.ndarray] | None:
        """S_t and its covariance from the LoS arrays (information-form combination)."""
        if not los:
            return None
        info = np.zeros((3, 3))
        vec = np.zeros(3)
        p_now = self.position
        rays = [ray for ray in los if ray[1][2] >= 0.02]   # (grazing DoAs give no coordinate)
        n_rays = len(rays)
        for pose, u, sxy in rays:
            qv = u / u[2]
            h_state = float(pose.normal_site @ (p_now - pose.centre_m))
            var_state = float(pose.normal_site @ self.P @ pose.normal_site)
            h_est = None
            past = self._past(pose.id, t_h - self.tau_s)
            if past is not None:
                t1, u1, z1, s1 = past
                if motion == "vertical":
                    he = height_vertical(u1, u, self.z_dyn - z1, sigma_xy=sxy, dz_var_m2=(0.05 * abs(self.z_dyn - z1)) ** 2)
                    if he.valid:
                        h_est = (he.h_m + (self.z_dyn - z1), he.var_m2)
                elif motion == "horizontal":
                    dist = self.s_dyn - s1
                    he = height_horizontal(u1, u, dist, sigma_xy=sxy, distance_var_m2=(0.2 * dist) ** 2 + 0.01)
                    if he.valid:
                        h_est = (he.h_m, he.var_m2)
            if motion == "vertical":
                # a vertical flight keeps the horizontal position: the height follows from the
                # elevation at the held in-plane range, h = r_plane / |q_xy| (this does not
                # depend on the sign or scale of the acoustic climb estimate, which on real
                # renders is unreliable); eq. 6 joins it only where it agrees
                d = p_now - pose.centre_m
                r_plane = float(np.linalg.norm(d - (pose.normal_site @ d) * pose.normal_site))
                qn = float(np.linalg.norm(qv[:2]))
                if qn > 1e-6 and r_plane > 0.05:
                    ip = np.eye(3) - np.outer(pose.normal_site, pose.normal_site)
                    var_r = float(np.trace(ip @ self.P @ ip)) / 2.0
                    h_geo = (r_plane / qn, var_r / qn**2 + (r_plane / qn) ** 2 * (sxy / max(qn, 1e-3)) ** 2 + 1e-3)
                    if h_est is not None and np.isfinite(h_est[1]) and \
                            (h_est[0] - h_geo[0]) ** 2 <= 9.0 * (h_est[1] + h_geo[1]):
                        w1, w2 = 1.0 / h_est[1], 1.0 / h_geo[1]
                        h_est = ((w1 * h_est[0] + w2 * h_geo[0]) / (w1 + w2), 1.0 / (w1 + w2))
                    else:
                        h_est = h_geo
                    var_state = max(var_state, 0.25)   # the height changes: the cache is stale
            elif h_est is not None and np.isfinite(h_est[1]):
                # one window's eq. 5/6 is noisy (the acoustic speed / climb is biased): floor
                # its variance and gate it against the cached height, so one bad window
                # cannot drag the height to the array plane (a fixed point: a low height
                # gives a coordinate near the array, which keeps the height low)
                var_e = max(h_est[1], (self.eq_rel_sigma * h_est[0]) ** 2)
                if (h_est[0] - h_state) ** 2 > self.eq_gate**2 * (var_e + var_state):
                    h_est = None
                else:
                    h_est = (h_est[0], var_e)
            if (h_est is None or not np.isfinite(h_est[1])) and h_state < self.h_cached_min_m:
                # on the floor beside a floor array the cached height is the clamp, not a
                # measurement: S = c + h q at a grazing elevation would place the drone
                # anywhere along the ray (a reflection at the take-off put it on the array)
                continue
            if h_est is None or not np.isfinite(h_est[1]):
                h, var_h = h_state, max(var_state, 0.01)
                if n_rays >= self.cached_multi_rays:
                    # the cached height is the filter's own estimate, not a measurement: held
                    # at the filter's (small) sigma, every ray's coordinate sat at the state's
                    # height, so the arrays all "agreed" with a wrong one (a tuning render came
                    # back into region A from the deep aisle 3.5 m high with four arrays in LoS,
                    # and the height drained at 0.04 m/s). Weighed as known to a metre, the
                    # rays' intersection places the drone; with two rays, one of them possibly
                    # a bent path the variance test missed, it is not checked, so three
                    var_h = max(var_h, self.cached_multi_sigma_m**2)
            else:
                # eq. 5/6 are noisy per window: weigh them against the current height
                w1, w2 = 1.0 / max(h_est[1], 1e-4), 1.0 / max(var_state, 1e-4)
                h = (w1 * h_est[0] + w2 * h_state) / (w1 + w2)
                var_h = max(1.0 / (w1 + w2), var_state * 0.5, 1e-3)
            if not np.isfinite(h):
                h, var_h = h_state, max(var_state, 0.01)
            # clamp the height to the array's open side instead of dropping the array: a
            # height at or below the plane (take-off on the floor, a wrong-signed climb) must
            # not lock the filter out of its coordinates
            h = max(h, self.h_min_m)
            s = pose.centre_m + pose.rotation @ (h * qv)
            q_site = pose.rotation @ qv
            # S = c + R h q(u): DoA noise enters through q_xy (cov sigma_xy^2 J J^T, height.py),
            # the height's through q itself
            c_arr = np.zeros((3, 3))
            c_arr[:2, :2] = h**2 * q_covariance(u, sxy)
            cov = pose.rotation @ c_arr @ pose.rotation.T + var_h * np.outer(q_site, q_site) + np.eye(3) * 1e-4
            w = np.linalg.inv(cov)
            info += w
            vec += w @ s
        if not info.any():
            return None
        cov = np.linalg.inv(info)
        return cov @ vec, cov

    def _clamp_open_side(self) -> None:
        """Project every hypothesis onto the open side of every array (n . (x - c) >= h_min)."""
        for pose in self.poses:
            n = pose.normal_site
            for h in self.hyps:
                d = float(n @ (h.kf.x[:, 0] - pose.centre_m))
                if d < self.h_min_m:
                    h.kf.x[:, 0] += (self.h_min_m - d) * n

    def _past(self, aid: str, t_target: float):
        hist = self._hist.get(aid)
        if not hist:
            return None
        best = None
        for rec in hist:
            if rec[0] <= t_target:
                best = rec
        if best is None or t_target - best[0] > 0.2:
            return None
        return best

    def altitude(self, z_m: float, sigma_m: float) -> None:
        for h in self.hyps:
            h.kf.update(np.array([[z_m]]), R=np.array([[sigma_m**2]]), H=np.array([[0.0, 0.0, 1.0]]))
