"""Site ENU <-> MAVLink local NED, and geodetic conversion about the site origin.

Site frame (DESIGN.md): ENU metres, x east, y north, z up. MAVLink local frame: NED about the
same origin, so ``north = y``, ``east = x``, ``down = -z``. The map is the permutation

    P = [[0, 1, 0],
         [1, 0, 0],
         [0, 0, -1]],   p_ned = P p_enu,   C_ned = P C_enu P^T,

which is its own inverse. Geodetic conversion uses pymap3d (WGS-84) about
:class:`aim_mav.config.GeodeticOrigin`; height is ellipsoidal-as-given (MAVLink's origin
altitude is AMSL; we pass the site's ``alt_m`` through unchanged on both sides, so the
convention cancels).
"""

from __future__ import annotations

import numpy as np

from aim_mav.config import GeodeticOrigin

__all__ = ["ENU_TO_NED", "enu_to_ned", "ned_to_enu", "cov_enu_to_ned", "enu_to_geodetic", "geodetic_to_enu"]

ENU_TO_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def enu_to_ned(v_enu) -> np.ndarray:
    """(east, north, up) -> (north, east, down); works on [shape=(..., 3)]."""
    v = np.asarray(v_enu, dtype=float)
    if v.ndim == 1:  # one vector (every message): no stacking machinery
        return np.array([v[1], v[0], -v[2]])
    return np.stack([v[..., 1], v[..., 0], -v[..., 2]], axis=-1)


def ned_to_enu(v_ned) -> np.ndarray:
    """(north, east, down) -> (east, north, up); the same permutation (P = P^-1)."""
    return enu_to_ned(v_ned)


def cov_enu_to_ned(cov_enu) -> np.ndarray:
    """C_ned = P C_enu P^T for a 3x3 covariance (or P6 = diag(P, P) for 6x6)."""
    c = np.asarray(cov_enu, dtype=float)
    if c.shape == (3, 3):
        p = ENU_TO_NED
    elif c.shape == (6, 6):
        p = np.zeros((6, 6))
        p[:3, :3] = ENU_TO_NED
        p[3:, 3:] = ENU_TO_NED
    else:
        raise ValueError(f"covariance shape {c.shape} must be (3, 3) or (6, 6)")
    return p @ c @ p.T


def enu_to_geodetic(position_m, origin: GeodeticOrigin) -> tuple[float, float, float]:
    """Site ENU metres -> (lat_deg, lon_deg, alt_m) with pymap3d.enu2geodetic (WGS-84)."""
    import pymap3d

    e, n, u = (float(x) for x in position_m)
    lat, lon, alt = pymap3d.enu2geodetic(e, n, u, origin.lat_deg, origin.lon_deg, origin.alt_m)
    return float(lat), float(lon), float(alt)


def geodetic_to_enu(lat_deg: float, lon_deg: float, alt_m: float, origin: GeodeticOrigin) -> tuple[float, float, float]:
    """(lat_deg, lon_deg, alt_m) -> site ENU metres with pymap3d.geodetic2enu."""
    import pymap3d

    e, n, u = pymap3d.geodetic2enu(lat_deg, lon_deg, alt_m, origin.lat_deg, origin.lon_deg, origin.alt_m)
    return float(e), float(n), float(u)
