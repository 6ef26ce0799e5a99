"""Height above the array plane from eqs. 5 and 6, in vector form, with a variance.

With the DoA ``u`` in the array frame (``u_z = sin el > 0``: the drone is on the array's
open side) write ``q = u / u_z = (tan(phi) cos(alpha), tan(phi) sin(alpha), 1)``; the
position in the array frame is ``h q`` with ``h`` the height above the array plane.

* Motion parallel to the array plane (eq. 5, vector form): ``h |q_xy(t+tau) - q_xy(t)| =
  d`` with ``d = v_h tau + a_h tau^2 / 2`` the distance flown, so ``h = d / |dq_xy|``.
* Motion along the normal (eq. 6): ``h_t = dz |q_xy(t+tau)| / (|q_xy(t)| - |q_xy(t+tau)|)``.

Variance by first-order propagation of the DoA noise (planar-array model of
``geometry.py``: isotropic rms ``sigma_xy`` on ``u_xy``). ``q_xy = u_xy / sqrt(1 - |u_xy|^2)``
has Jacobian ``J = I / s + u_xy u_xy^T / s^3`` (``s = u_z``), so
``cov(q_xy) = sigma_xy^2 J J^T``. Both equations divide by a DoA *difference*: when the DoA
barely moves (slow flight, far drone, short tau) or the drone is overhead (``|q_xy| -> 0``
in eq. 6) the variance blows up. The filter must use the variance, not just the value.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["HeightEstimate", "q_from_unit", "q_covariance", "height_horizontal", "height_vertical"]


@dataclass(frozen=True)
class HeightEstimate:
    """Height above the array plane (m) and its variance (m^2); nan / inf when degenerate."""

    h_m: float
    var_m2: float

    @property
    def valid(self) -> bool:
        return bool(np.isfinite(self.h_m) and np.isfinite(self.var_m2) and self.h_m > 0)

    @property
    def sigma_m(self) -> float:
        return float(np.sqrt(self.var_m2)) if np.isfinite(self.var_m2) else float("inf")


_BAD = HeightEstimate(float("nan"), float("inf"))
_MIN_UZ = 0.02  # below ~1.1 deg elevation q is not usable


def q_from_unit(u_array: np.ndarray) -> np.ndarray:
    """q = u / u_z (array frame); nan if the source is (nearly) in the array plane."""
    u = np.asarray(u_array, dtype=float)
    if u[2] < _MIN_UZ:
        return np.full(3, np.nan)
    return u / u[2]


def q_covariance(u_array: np.ndarray, sigma_xy: float) -> np.ndarray:
    """2x2 covariance of q_xy for isotropic in-plane DoA noise ``sigma_xy``."""
    u = np.asarray(u_array, dtype=float)
    s = max(float(u[2]), _MIN_UZ)
    uxy = u[:2]
    j = np.eye(2) / s + np.outer(uxy, uxy) / s**3
    return sigma_xy**2 * (j @ j.T)


def height_horizontal(
    u1: np.ndarray,
    u2: np.ndarray,
    distance_m: float,
    *,
    sigma_xy: float,
    distance_var_m2: float = 0.0,
    min_snr: float = 3.0,
) -> HeightEstimate:
    """Eq. 5 in vector form: h = distance / |q_xy(u2) - q_xy(u1)|, with its variance.

    ``distance_m`` is ``v_h tau + a_h tau^2 / 2`` (parallel to the array plane) and
    ``distance_var_m2`` its variance. ``var(h) = (sigma_d / |dq|)^2 + (h / |dq|)^2 var(|dq|)``.
    Invalid (nan, inf) unless ``|dq|`` exceeds ``min_snr`` times its own noise: a DoA that
    barely moved gives a |dq| that is mostly noise, biased upwards, hence an h biased low.
    """
    q1, q2 = q_from_unit(u1), q_from_unit(u2)
    if not (np.isfinite(q1).all() and np.isfinite(q2).all()) or not np.isfinite(distance_m) or distance_m <= 0:
        return _BAD
    dq = q2[:2] - q1[:2]
    n = float(np.linalg.norm(dq))
    if n < 1e-9:
        return _BAD
    dhat = dq / n
    var_n = float(dhat @ (q_covariance(u1, sigma_xy) + q_covariance(u2, sigma_xy)) @ dhat)
    if n < min_snr * np.sqrt(var_n):
        return _BAD   # the DoA did not move significantly: |dq| is mostly noise (and biased up)
    h = distance_m / n
    var = distance_var_m2 / n**2 + (h / n) ** 2 * var_n
    return HeightEstimate(h, var)


def height_vertical(
    u1: np.ndarray,
    u2: np.ndarray,
    dz_m: float,
    *,
    sigma_xy: float,
    dz_var_m2: float = 0.0,
    min_snr: float = 3.0,
) -> HeightEstimate:
    """Eq. 6: h_t = dz |q_xy(t+tau)| / (|q_xy(t)| - |q_xy(t+tau)|), with its variance.

    ``u1`` at t, ``u2`` at t + tau, ``dz_m`` the climb along the array normal between
    them (negative when descending). With a = |q_xy(t)|, b = |q_xy(t+tau)|:
    dh/da = -dz b / (a-b)^2, dh/db = dz a / (a-b)^2, dh/ddz = b / (a-b). Invalid unless
    ``|a - b|`` exceeds ``min_snr`` times its noise.
    """
    q1, q2 = q_from_unit(u1), q_from_unit(u2)
    if not (np.isfinite(q1).all() and np.isfinite(q2).all()) or not np.isfinite(dz_m):
        return _BAD
    a = float(np.linalg.norm(q1[:2]))
    b = float(np.linalg.norm(q2[:2]))
    den = a - b
    if abs(den) < 1e-9 or a < 1e-9 or b < 1e-9:
        return _BAD
    h = dz_m * b / den
    # radial variance of |q_xy|: project cov(q_xy) on the radial direction
    va = float((q1[:2] / a) @ q_covariance(u1, sigma_xy) @ (q1[:2] / a))
    vb = float((q2[:2] / b) @ q_covariance(u2, sigma_xy) @ (q2[:2] / b))
    if abs(den) < min_snr * np.sqrt(va + vb):
        return _BAD   # |q_xy| did not change significantly
    dha = -dz_m * b / den**2
    dhb = dz_m * a / den**2
    dhz = b / den
    var = dha**2 * va + dhb**2 * vb + dhz**2 * dz_var_m2
    return HeightEstimate(h, var)
