"""Least-squares intersection of bearing lines: the baseline the paper compares against (Sec. 7.1).

Each array i at ``o_i`` sees the source along a unit ``d_i`` (site frame). With the
projector ``P_i = I - d_i d_i^T`` onto the plane normal to the line, the point minimising

    J(p) = sum_i w_i |P_i (p - o_i)|^2

solves the normal equations ``(sum_i w_i P_i) p = sum_i w_i P_i o_i``. Weights
``w_i = 1 / (sigma_i r_i)^2`` (perpendicular miss distance of a bearing with angular rms
``sigma_i`` at range ``r_i``) make ``A^-1 = (sum_i w_i P_i)^-1`` the position covariance;
since ``r_i`` depends on ``p``, the solution is reweighted once. Two or more non-parallel
lines are needed; near-parallel lines make ``A`` ill-conditioned, which the returned
``condition`` reports.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from aim_mav.records import Observation
from aim_mav.tracking.errors import TrackingError
from aim_mav.config import ArrayPlacement
from aim_mav.tracking.geometry import ArrayPose, poses_from_placements

__all__ = ["Triangulation", "triangulate", "triangulate_observations", "triangulate_window"]


@dataclass(frozen=True, eq=False)
class Triangulation:
    """A least-squares bearing intersection.

    ``point_m`` site frame; ``covariance`` [3x3] m^2 (from the angular sigmas given);
    ``residual_m`` rms perpendicular miss distance of the lines from the point;
    ``condition`` of the normal matrix (large: near-parallel bearings); ``n_lines`` used.
    """

    point_m: np.ndarray
    covariance: np.ndarray
    residual_m: float
    condition: float
    n_lines: int

    @property
    def position_m(self) -> np.ndarray:
        """Alias of ``point_m`` (the name the estimate records use)."""
        return self.point_m


def _solve(o: np.ndarray, d: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    eye = np.eye(3)
    proj = eye[None, :, :] - d[:, :, None] * d[:, None, :]          # (k, 3, 3)
    a = np.einsum("k,kij->ij", w, proj)
    b = np.einsum("k,kij,kj->i", w, proj, o)
    try:
        return a, np.linalg.solve(a, b)
    except np.linalg.LinAlgError as err:
        raise TrackingError("triangulate: bearing lines are (nearly) parallel (singular normal matrix)") from err


def triangulate(
    origins_m: np.ndarray,
    directions: np.ndarray,
    *,
    sigma_rad: np.ndarray | float = np.radians(1.0),
    max_condition: float = 1e8,
) -> Triangulation:
    """Least-squares intersection of bearing lines ``o_i + s d_i`` (see the module docstring).

    ``origins_m`` [shape=(k, 3)] array centres, ``directions`` [shape=(k, 3)] bearings
    (normalised here), ``sigma_rad`` their angular rms (scalar or per line).
    Raises :class:`TrackingError` for fewer than two lines, bad shapes, or (near-)parallel lines.
    """
    o = np.asarray(origins_m, dtype=float)
    d = np.asarray(directions, dtype=float)
    if o.ndim != 2 or o.shape[1] != 3 or d.shape != o.shape:
        raise TrackingError(
            f"triangulate: origins_m and directions must both have shape (k, 3); got {o.shape} and {d.shape}"
        )
    if o.shape[0] < 2:
        raise TrackingError(f"triangulate: need at least 2 bearing lines, got {o.shape[0]}")
    if not (np.isfinite(o).all() and np.isfinite(d).all()):
        raise TrackingError("triangulate: origins_m and directions must be finite")
    norms = np.linalg.norm(d, axis=1)
    if (norms < 1e-12).any():
        raise TrackingError("triangulate: a direction has zero length")
    d = d / norms[:, None]
    sig = np.broadcast_to(np.asarray(sigma_rad, dtype=float), (o.shape[0],))
    if not (sig > 0).all():
        raise TrackingError(f"triangulate: sigma_rad must be > 0, got {sig.tolist()}")
    w = 1.0 / sig**2
    a, p = _solve(o, d, w)
    cond = float(np.linalg.cond(a))
    if not np.isfinite(cond) or cond > max_condition:
        raise TrackingError(f"triangulate: bearing lines are (nearly) parallel (condition {cond:.3g})")
    # Reweight by range so that A^-1 is a covariance in m^2.
    r = np.maximum(np.linalg.norm(p[None, :] - o, axis=1), 0.1)
    w = 1.0 / (sig * r) ** 2
    a, p = _solve(o, d, w)
    rel = p[None, :] - o
    miss = rel - (rel * d).sum(1)[:, None] * d
    return Triangulation(
        point_m=p,
        covariance=np.linalg.inv(a),
        residual_m=float(np.sqrt((miss**2).sum(1).mean())),
        condition=float(np.linalg.cond(a)),
        n_lines=int(o.shape[0]),
    )


def triangulate_observations(
    poses: Mapping[str, ArrayPose],
    observations: Sequence[Observation],
    *,
    sigma_rad: float = np.radians(1.0),
    min_quality: float = 0.0,
    max_condition: float = 1e6,
) -> Triangulation | None:
    """Triangulate one window: every observation with a DoA of quality >= ``min_quality``.

    This is the paper's baseline: it uses every array that hears the drone, LoS or not
    (triangulation has no way to tell). Returns None when fewer than two usable bearings
    exist or they are near-parallel.
    """
    origins, dirs = [], []
    for ob in observations:
        if ob.doa is None or not np.isfinite(ob.doa.azimuth_rad) or not np.isfinite(ob.doa.elevation_rad):
            continue
        if not ob.doa.quality >= min_quality:
            continue
        pose = poses.get(ob.array_id)
        if pose is None:
            raise TrackingError(f"triangulate_observations: unknown array id '{ob.array_id}' (known: {', '.join(poses)})")
        origins.append(pose.centre_m)
        dirs.append(pose.bearing_site(ob.doa))
    if len(origins) < 2:
        return None
    try:
        return triangulate(np.array(origins), np.array(dirs), sigma_rad=sigma_rad, max_condition=max_condition)
    except TrackingError:
        return None


def triangulate_window(
    arrays: Sequence[ArrayPlacement],
    observations: Sequence[Observation],
    *,
    sigma_rad: float = np.radians(1.0),
    min_quality: float = 0.0,
) -> Triangulation | None:
    """:func:`triangulate_observations` for one window, taking the arrays' placements.

    For a whole recording build the poses once (``poses_from_placements``) and call
    :func:`triangulate_observations` per window instead.
    """
    return triangulate_observations(poses_from_placements(arrays), observations, sigma_rad=sigma_rad,
                                    min_quality=min_quality)
