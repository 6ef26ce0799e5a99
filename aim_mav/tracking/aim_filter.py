"""The default ("aim") filter: an EKF on [x y z vx vy vz] (site frame, emission time).

Built on :class:`filterpy.kalman.ExtendedKalmanFilter` (Joseph-form covariance update). The
hot path calls its pieces directly (:class:`_Ekf`): the update takes the precomputed
Jacobian and prediction and gates on the innovation covariance it forms anyway, and the
process matrices are reused buffers; the arithmetic is filterpy's, operation for operation.

Process model: constant velocity driven by white acceleration (per axis,
``Q = q [[dt^3/3, dt^2/2], [dt^2/2, dt]]``, horizontal and vertical densities set per motion
class) plus the acoustic vertical acceleration as a control input (eq. 4 corrected):
``B = [0, 0, dt^2/2, 0, 0, dt]^T``, ``u = a_z``.

Bearing update (nonlinear). Array i at ``c_i`` with rotation ``R_i`` (array -> site)
hears the drone at its own emission time ``t_i = t_h - r_i / c``, offset ``dt_i = t_i - t_e``
from the state's epoch ``t_e``; the predicted line of sight in the array frame is
``d = R_i^T (p + v dt_i - c_i)``, ``r = |d|``, ``u = d / r``. A planar array measures the
in-plane part of the direction, so the measurement is ``z = u_xy`` of the DoA with
``h(x) = u_xy`` of the prediction and an isotropic ``R = sigma_xy^2 I`` (``geometry.py``).
This keeps the true noise shape: elevation near the array plane is weak (``d|u_xy| =
-sin(el) d el``), there is no azimuth wrap-around and no singularity overhead. With
``d u / d p = (I - u u^T) R_i^T / r`` the Jacobian is

    H = [ J , dt_i J ],    J = first two rows of (I - u u^T) R_i^T / r     (2 x 6)

A Mahalanobis gate on the innovation rejects outliers.

Bias sensitivities (optional, :meth:`AimFilter.track_biases`): the filter takes each
window's DoA error as independent, but part of it is a bias of the array's that varies
slowly with where the drone is (reflections). Alongside the state the filter can carry
``S = d x / d b``, the sensitivity of its estimate to a constant azimuth and elevation bias
of each array's DoA, propagated with the filter's own gains (a consider analysis: ``S <- F S``
in the prediction, ``S <- (I - K H) S + K D`` in an update whose measurement moves by ``D b``
with the biases, ``D = 0`` for the pseudo-measurements). The state and P never see it; the
tracker adds ``S B S^T`` to the covariance it reports (B: the biases' variances).

Level (optional, ``n_level`` extra states): the band level of array k follows spherical
spreading, ``L_k = L0_k - 20 log10 r_k``, with the unknown source level L0_k (array gain,
drone loudness) a slowly wandering state. Level *changes* then carry range changes: the one
radial cue a single array has besides the elevation (approaching from 13 m to 7 m is +5 dB).

Echo delay (optional, with the mirror state): the path difference of the drone's ceiling
image and the drone at a floor array, a range cue (:meth:`AimFilter.echo_delay_terms`).

Linear pseudo-measurements: zero velocity (hover/yaw: ZUPT), zero vertical velocity
(horizontal flight), zero horizontal velocity (vertical flight), telemetry altitude (z),
distance from a predefined route (the two components normal to the nearest segment).

Observability, honestly: with one planar array the bearing fixes two of three position
coordinates; the range comes from the dynamics -- the acoustic a_z of a climb or descent
(vertical displacement known from sound, bearing change observed: eq. 6) and the level
altitude of horizontal flight (v_z = 0) -- and from the aids. A single array watching a
drone that only flies level at an unknown height cannot recover the height better than
its prior.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from aim_mav.tracking._filterpy import ExtendedKalmanFilter  # filterpy's, without scipy.stats

__all__ = ["AimFilter", "doa_bias_jacobian"]


_DIRECT = np.ones(3)                    # the drone itself
_EYE3 = np.eye(3)
_MIRROR = np.array([1.0, 1.0, -1.0])    # its image in a horizontal mirror


_AZIMUTH_BIAS = np.array([[1.0, 0.0]])      # an azimuth moves with the azimuth bias alone


def doa_bias_jacobian(u_array: np.ndarray | None) -> np.ndarray:
    """How a measurement moves with the DoA's (azimuth, elevation) biases: for a bearing
    (:meth:`AimFilter.bearing_terms`) ``d u_xy / d (az, el)`` at the array-frame unit vector
    ``u_array`` [2 x 2]; for an azimuth alone (``u_array`` None, :meth:`AimFilter.azimuth_terms`)
    ``[1, 0]`` [1 x 2]."""
    if u_array is None:
        return _AZIMUTH_BIAS
    ce = math.hypot(float(u_array[0]), float(u_array[1]))
    se = float(u_array[2])
    ca, sa = (float(u_array[0]) / ce, float(u_array[1]) / ce) if ce > 1e-9 else (1.0, 0.0)
    return np.array([[-ce * sa, -se * ca], [ce * ca, -se * sa]])


def _inv(s: np.ndarray) -> np.ndarray:
    """``scipy.linalg.inv`` as filterpy calls it; a 1 x 1 matrix as ``1 / s`` (what LAPACK
    computes for it, bit for bit), without scipy's per-call dispatch."""
    if s.shape == (1, 1):
        if s[0, 0] == 0.0:
            raise np.linalg.LinAlgError("singular matrix")
        return 1.0 / s
    return scipy.linalg.inv(s, check_finite=False)


class _Ekf(ExtendedKalmanFilter):
    """filterpy's EKF with an update that takes H and h(x) as arrays and can gate.

    :meth:`ExtendedKalmanFilter.update` evaluates callables for H and h(x), deep-copies z
    and copies the posterior x and P (``x_post``, ``P_post``) on every call; over ~8 updates
    per window that bookkeeping costs as much as the algebra. :meth:`update_terms` performs
    the same operations in the same order (``PHT = P H^T``, ``S = H PHT + R``,
    ``K = PHT S^-1``, ``x += K y``, Joseph form ``P = (I - KH) P (I - KH)^T + K R K^T``), so
    the result is bit for bit filterpy's, and returns the innovation's squared Mahalanobis
    distance ``y^T S^-1 y`` from the same S^-1, skipping the update when it exceeds ``gate``.
    """

    bias_sens: np.ndarray | None = None    # d x / d b (AimFilter.track_biases), None: not tracked

    def update_terms(self, z: np.ndarray, hx: np.ndarray, H: np.ndarray, R: np.ndarray,
                     gate: float | None = None, bias: tuple[int, np.ndarray] | None = None) -> float:
        """The update; returns ``y^T S^-1 y`` (inf if S is singular or it is not finite) when
        ``gate`` is given, and then updates only if it is at most ``gate`` (0.0 without a gate).
        ``bias``: ``(col, D)``, the measurement's dependence ``D`` on the biases from column
        ``col`` on (for ``bias_sens``)."""
        PHT = np.dot(self.P, H.T)
        S = np.dot(H, PHT) + R
        y = np.subtract(z, hx)
        d2 = 0.0
        if gate is None:
            SI = _inv(S)
        else:
            try:
                SI = _inv(S)
            except (np.linalg.LinAlgError, ValueError):
                return math.inf
            d2 = float(np.dot(y.T, np.dot(SI, y))[0, 0])
            if not math.isfinite(d2):
                return math.inf
            if d2 > gate:
                return d2
        self.S, self.SI, self.y = S, SI, y
        self.K = K = PHT.dot(SI)
        self.x = self.x + np.dot(K, y)
        I_KH = self._I - np.dot(K, H)
        self.P = np.dot(I_KH, self.P).dot(I_KH.T) + np.dot(K, R).dot(K.T)
        if self.bias_sens is not None:
            sens = np.dot(I_KH, self.bias_sens)
            if bias is not None:     # (first column, D): this measurement moves by D b[col:col + D.cols]
                col, d = bias
                sens[:, col:col + d.shape[1]] += np.dot(K, d)
            self.bias_sens = sens
        self.z = z
        self._log_likelihood = self._likelihood = self._mahalanobis = None
        return d2


class AimFilter:
    """Wraps a filterpy EKF with the measurement functions above."""

    def __init__(self, x0: np.ndarray, p0: np.ndarray, t_s: float, *, n_level: int = 0,
                 level_init: np.ndarray | None = None, mirror: bool = False) -> None:
        self.n_level = n_level
        # optional last state: the height of a horizontal mirror (the ceiling), see image_bearing_terms
        self.i_mirror = 6 + n_level if mirror else -1
        self.mirror_init = False
        self.n = 6 + n_level + (1 if mirror else 0)
        x = np.zeros(self.n)
        x[: np.asarray(x0).size] = np.asarray(x0, dtype=float).ravel()
        p = np.eye(self.n) * 100.0
        p0 = np.asarray(p0, dtype=float)
        p[: p0.shape[0], : p0.shape[1]] = p0
        self.ekf = _Ekf(dim_x=self.n, dim_z=2)
        self.ekf.x = x.reshape(self.n, 1)
        self.ekf.P = p
        # predict's F, Q, B: fixed structure, only the dt entries change (filled in predict)
        self.ekf.F = np.eye(self.n)
        self.ekf.Q = np.zeros((self.n, self.n))
        self.ekf.B = np.zeros((self.n, 1))
        self._u = np.zeros((1, 1))
        self._zupt_terms: dict[tuple[tuple[int, ...], float], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self.t_s = float(t_s)
        self.level_init = np.zeros(n_level, dtype=bool) if level_init is None else level_init.copy()

    def copy(self) -> AimFilter:
        f = AimFilter(self.x.copy(), self.P.copy(), self.t_s, n_level=self.n_level, level_init=self.level_init,
                      mirror=self.i_mirror >= 0)
        f.mirror_init = self.mirror_init
        if self.ekf.bias_sens is not None:
            f.ekf.bias_sens = self.ekf.bias_sens.copy()
        return f

    # ------------------------------------------------------------------ bias sensitivities
    def track_biases(self, n_bias: int) -> None:
        """Carry ``d x / d b`` for ``n_bias`` constant DoA biases from now on (zero so far)."""
        self.ekf.bias_sens = np.zeros((self.n, int(n_bias)))

    @property
    def bias_sensitivity(self) -> np.ndarray | None:
        """``d x / d b`` [shape=(n, n_bias)], None when not tracked."""
        return self.ekf.bias_sens

    def _forget_sensitivity(self, rows) -> None:
        """States set afresh (a jump, a first value) do not depend on the biases so far."""
        if self.ekf.bias_sens is not None:
            self.ekf.bias_sens[rows, :] = 0.0

    @property
    def mirror_z(self) -> float | None:
        """The mirror (ceiling) height state, None until initialised."""
        return float(self.ekf.x[self.i_mirror, 0]) if self.i_mirror >= 0 and self.mirror_init else None

    def init_mirror(self, z_m: float, sigma_m: float) -> None:
        i = self.i_mirror
        if i < 0:
            return
        self.ekf.x[i, 0] = z_m
        self.ekf.P[i, :] = 0.0
        self.ekf.P[:, i] = 0.0
        self.ekf.P[i, i] = sigma_m**2
        self.mirror_init = True
        self._forget_sensitivity(i)

    def init_mirror_from(self, z_m: float, dz_dx: np.ndarray, sigma_m: float) -> None:
        """Start the mirror height at ``z_m``, a function of the state with gradient ``dz_dx``
        [n] plus independent noise ``sigma_m``: its covariance with the state is
        ``dz_dx^T P`` (a height computed from where the filter thinks the drone is moves
        with that position, as a landmark's first sighting does in SLAM)."""
        i = self.i_mirror
        if i < 0:
            return
        g = np.asarray(dz_dx, dtype=float).copy()
        g[i] = 0.0
        row = g @ self.ekf.P
        self.ekf.x[i, 0] = z_m
        self.ekf.P[i, :] = row
        self.ekf.P[:, i] = row
        self.ekf.P[i, i] = float(row @ g) + sigma_m**2
        self.mirror_init = True
        self._forget_sensitivity(i)

    # ------------------------------------------------------------------ state
    @property
    def x(self) -> np.ndarray:
        return self.ekf.x[:, 0]

    @property
    def P(self) -> np.ndarray:
        return self.ekf.P

    @property
    def position(self) -> np.ndarray:
        return self.ekf.x[:3, 0]

    @property
    def velocity(self) -> np.ndarray:
        return self.ekf.x[3:6, 0]

    # ------------------------------------------------------------------ predict
    def predict(self, t_s: float, *, q_h: float, q_v: float, q_level: float, a_z_m_s2: float = 0.0) -> None:
        """Propagate to ``t_s`` with white-acceleration densities ``q_h, q_v`` (m^2/s^3) and a
        random walk of density ``q_level`` (dB^2/s) for the source levels."""
        dt = float(t_s) - self.t_s
        if dt <= 0.0:
            return
        f, q, b = self.ekf.F, self.ekf.Q, self.ekf.B
        f[0, 3] = f[1, 4] = f[2, 5] = dt
        for k in range(6, 6 + self.n_level):
            q[k, k] = q_level * dt
        if self.i_mirror >= 0:
            q[self.i_mirror, self.i_mirror] = 1e-4 * dt      # a ceiling does not move
        for k, qa in ((0, q_h), (1, q_h), (2, q_v)):
            q[k, k] = qa * dt**3 / 3.0
            q[k, k + 3] = q[k + 3, k] = qa * dt**2 / 2.0
            q[k + 3, k + 3] = qa * dt
        b[2, 0], b[5, 0] = 0.5 * dt**2, dt
        self._u[0, 0] = a_z_m_s2 if math.isfinite(a_z_m_s2) else 0.0
        self.ekf.predict(u=self._u)
        if self.ekf.bias_sens is not None:
            self.ekf.bias_sens = np.dot(f, self.ekf.bias_sens)
        self.t_s = float(t_s)

    # ------------------------------------------------------------------ bearing
    def bearing_terms(self, centre_m: np.ndarray, rotation: np.ndarray, u_meas_array: np.ndarray, dt_i_s: float,
                      sigma_xy: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(z [2x1], h(x) [2x1], H [2x6], R [2x2]) of one bearing (see the module docstring)."""
        z, hx, h, rr, _ = self._point_bearing(centre_m, rotation, u_meas_array, dt_i_s, sigma_xy, _DIRECT, 0.0)
        return z, hx, h, rr

    def echo_delay_terms(self, centre_m: np.ndarray) -> tuple[float, np.ndarray]:
        """The ceiling echo's path difference at an array at ``centre_m``, ``|p' - a| - |p - a|``
        with ``p' = M p + (0, 0, 2 z_m)`` the image in the mirror state's height, and its
        Jacobian [1 x n] (position and mirror height; the echo left the drone a few ms before
        the direct sound, a centimetre of flight: neglected). Needs the mirror state set."""
        if not self.mirror_init:
            raise ValueError("echo_delay_terms: the mirror height is not set")
        x = self.ekf.x[:, 0]
        d = x[:3] - centre_m
        di = np.array([d[0], d[1], 2.0 * x[self.i_mirror] - x[2] - centre_m[2]])
        r, ri = float(np.linalg.norm(d)), float(np.linalg.norm(di))
        h = np.zeros((1, self.n))
        h[0, :3] = di / ri * _MIRROR - d / r
        h[0, self.i_mirror] = 2.0 * di[2] / ri
        return ri - r, h

    def image_bearing_terms(self, centre_m: np.ndarray, rotation: np.ndarray, u_meas_array: np.ndarray,
                            dt_i_s: float, sigma_xy: float, mirror_z_m: float | None = None
                            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`bearing_terms` of the first-order image of the drone in a horizontal mirror
        (a ceiling) at height z_m: the image is ``M p + (0, 0, 2 z_m)`` with
        ``M = diag(1, 1, -1)``, so ``d = R_i^T (M (p + v dt_i) + (0, 0, 2 z_m) - c_i)`` and the
        Jacobian is the direct path's times M; with the mirror state (``mirror_z_m`` None) also
        d/dz_m = 2 x the direct path's z column."""
        with_state = mirror_z_m is None
        if with_state:
            mirror_z_m = float(self.ekf.x[self.i_mirror, 0])
        z, hx, h, rr, j0 = self._point_bearing(centre_m, rotation, u_meas_array, dt_i_s, sigma_xy, _MIRROR,
                                               2.0 * mirror_z_m)
        if with_state:
            h[:, self.i_mirror] = 2.0 * j0[:, 2]
        return z, hx, h, rr

    def _point_bearing(self, centre_m: np.ndarray, rotation: np.ndarray, u_meas_array: np.ndarray, dt_i_s: float,
                       sigma_xy: float, m: np.ndarray, z_offset_m: float) -> tuple:
        """Bearing terms of the point ``m * (p + v dt_i) + (0, 0, z_offset)`` (m: +-1 per axis),
        plus the unmirrored Jacobian d u_xy / d q."""
        direct = m is _DIRECT      # (m = 1 skipped: multiplying by 1.0 changes nothing)
        q = self.position + self.velocity * dt_i_s
        if not direct:
            q = m * q
        q[2] += z_offset_m
        d = rotation.T @ (q - centre_m)
        r = max(math.sqrt(float(d.dot(d))), 0.05)
        u = d / r
        j0 = ((_EYE3 - u[:, None] * u[None, :]) @ rotation.T / r)[:2]      # d u_xy / d q
        j = j0 if direct else j0 * m[None, :]
        h = np.zeros((2, self.n))
        h[:, :3] = j
        h[:, 3:6] = dt_i_s * j
        z = np.asarray(u_meas_array[:2], dtype=float).reshape(2, 1)
        s2 = sigma_xy**2
        rr = np.array([[s2, 0.0], [0.0, s2]])
        return z, u[:2].reshape(2, 1), h, rr, j0

    def azimuth_terms(self, centre_m: np.ndarray, rotation: np.ndarray, azimuth_rad: float, dt_i_s: float,
                      sigma_rad: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(z, h(x), H, R) of an azimuth-only bearing: ``h = atan2(d_y, d_x)`` with
        ``d = R_i^T (p + v dt_i - c_i)``, ``dh/dd = (-d_y, d_x, 0) / (d_x^2 + d_y^2)``; z is
        unwrapped to within pi of h. Used when the elevation is not the direct path's (a
        ceiling reflection or a diffraction over an obstacle keeps the azimuth, not the
        elevation)."""
        p, v = self.position, self.velocity
        d = rotation.T @ (p + v * dt_i_s - centre_m)
        rh2 = max(float(d[0] ** 2 + d[1] ** 2), 0.05)
        hx = math.atan2(float(d[1]), float(d[0]))
        j = (np.array([-d[1], d[0], 0.0]) / rh2) @ rotation.T
        h = np.zeros((1, self.n))
        h[0, :3] = j
        h[0, 3:6] = dt_i_s * j
        dz = (float(azimuth_rad) - hx + math.pi) % (2.0 * math.pi) - math.pi
        return np.array([[hx + dz]]), np.array([[hx]]), h, np.array([[sigma_rad**2]])

    def update_terms(self, z: np.ndarray, hx: np.ndarray, h: np.ndarray, rr: np.ndarray, *,
                     gate_chi2: float | None = None, bias: tuple[int, np.ndarray] | None = None) -> float:
        """EKF update with a precomputed prediction ``hx`` and Jacobian ``h``. With
        ``gate_chi2``: returns the innovation's squared Mahalanobis distance ``y^T S^-1 y``
        (inf when S is singular) and updates only when it is at most ``gate_chi2``.
        ``bias``: ``(col, D)``, how the measurement moves with the DoA biases from column
        ``col`` on (see :meth:`track_biases`)."""
        return self.ekf.update_terms(z, hx, h, rr, gate_chi2, bias)

    # ------------------------------------------------------------------ linear pseudo-measurements
    def update_linear(self, z: np.ndarray, h: np.ndarray, rr: np.ndarray,
                      bias: tuple[int, np.ndarray] | None = None) -> None:
        z = np.asarray(z, dtype=float).reshape(-1, 1)
        h = np.asarray(h, dtype=float)
        self.ekf.update_terms(z, h @ self.ekf.x, h, np.asarray(rr, dtype=float), None, bias)

    def zero_velocity(self, axes: tuple[int, ...], sigma_m_s: float) -> None:
        """ZUPT on velocity components ``axes`` (0=vx, 1=vy, 2=vz)."""
        terms = self._zupt_terms.get((axes, sigma_m_s))
        if terms is None:       # (z, H, R) of this pseudo-measurement: fixed, built once
            h = np.zeros((len(axes), self.n))
            for j, a in enumerate(axes):
                h[j, 3 + a] = 1.0
            terms = self._zupt_terms[(axes, sigma_m_s)] = (np.zeros((len(axes), 1)), h,
                                                           np.eye(len(axes)) * sigma_m_s**2)
        z, h, rr = terms
        self.ekf.update_terms(z, h @ self.ekf.x, h, rr)

    def decay_velocity(self, axes: tuple[int, ...], alpha: float, sigma_m_s: float) -> None:
        """Velocity components ``axes`` relax toward 0 by ``alpha`` (= exp(-dt / tau)) while
        their variance relaxes toward ``sigma_m_s**2``: one step of an Ornstein-Uhlenbeck
        velocity. Unlike a zero-velocity pseudo-measurement it never shrinks the covariance: a
        track coasting without any bearing slows down, and its sigma says the drone may not
        have."""
        x, p = self.ekf.x, self.ekf.P
        for a in axes:
            i = 3 + a
            x[i, 0] *= alpha
            p[i, :] *= alpha
            p[:, i] *= alpha
            p[i, i] += (1.0 - alpha * alpha) * sigma_m_s**2
            if self.ekf.bias_sens is not None:
                self.ekf.bias_sens[i, :] *= alpha

    def speed(self, speed_m_s: float, sigma_m_s: float) -> None:
        """Horizontal speed |v_xy| (acoustic, eq. 3 integrated): h = |v_xy|,
        H = [0, 0, 0, vx / |v_xy|, vy / |v_xy|, 0]; skipped while |v_xy| < 0.1 m/s."""
        vx, vy = float(self.ekf.x[3, 0]), float(self.ekf.x[4, 0])
        n = math.hypot(vx, vy)
        if n < 0.1:
            return
        h = np.zeros((1, self.n))
        h[0, 3], h[0, 4] = vx / n, vy / n
        self.ekf.update_terms(np.array([[speed_m_s]]), np.array([[n]]), h, np.array([[sigma_m_s**2]]))

    def level(self, k: int, centre_m: np.ndarray, level_db: float, sigma_db: float, gate_chi2: float) -> bool:
        """Spherical spreading: ``level = L0_k - 20 log10 |p - c_k|`` with the array's source
        level L0_k a state (first call: initialised from the current range, variance 100 dB^2).
        Jacobian: dh/dp = -20 / ln(10) (p - c)^T / r^2, dh/dL0_k = 1. Returns False if gated out."""
        i = 6 + k
        d = self.position - centre_m
        r = max(math.sqrt(float(d.dot(d))), 0.3)
        if not self.level_init[k]:
            self.ekf.x[i, 0] = level_db + 20.0 * math.log10(r)
            self.ekf.P[i, :] = 0.0
            self.ekf.P[:, i] = 0.0
            self.ekf.P[i, i] = 100.0
            self.level_init[k] = True
            self._forget_sensitivity(i)
            return True
        h = np.zeros((1, self.n))
        h[0, :3] = -20.0 / math.log(10.0) * d / r**2
        h[0, i] = 1.0
        hx = np.array([[self.ekf.x[i, 0] - 20.0 * math.log10(r)]])
        z = np.array([[level_db]])
        rr = np.array([[sigma_db**2]])
        return self.ekf.update_terms(z, hx, h, rr, gate_chi2) <= gate_chi2

    def altitude(self, z_m: float, sigma_m: float, *, bias_row: np.ndarray | None = None) -> None:
        """A measured height. ``bias_row``: its sensitivity to the DoA biases (a height the
        filter itself held, :meth:`track_biases`), none for telemetry."""
        h = np.zeros((1, self.n))
        h[0, 2] = 1.0
        bias = None if bias_row is None else (0, np.asarray(bias_row, dtype=float).reshape(1, -1))
        self.update_linear(np.array([z_m]), h, np.array([[sigma_m**2]]), bias)

    def set_kinematics(self, p_m: np.ndarray, v_m_s: np.ndarray, cov_p: np.ndarray, cov_v: np.ndarray) -> None:
        """Replace position and velocity (a jump), with these covariances and no correlation
        with each other or the other states (levels, mirror height keep theirs)."""
        x, pp = self.ekf.x, self.ekf.P
        x[0:3, 0] = p_m
        x[3:6, 0] = v_m_s
        pp[:6, :] = 0.0
        pp[:, :6] = 0.0
        pp[0:3, 0:3] = cov_p
        pp[3:6, 3:6] = cov_v
        self._forget_sensitivity(slice(0, 6))

    def position_fix(self, p_m: np.ndarray, cov_m2: np.ndarray) -> None:
        h = np.zeros((3, self.n))
        h[:, :3] = np.eye(3)
        self.update_linear(np.asarray(p_m, dtype=float), h, cov_m2)
