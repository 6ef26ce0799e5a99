"""Bearings between the array frame and the site frame.

A DoA (DESIGN.md "Directions") is the unit vector from the array centre to the source in
the array frame: ``u = (cos el cos az, cos el sin az, sin el)``; the site-frame bearing is
``R u`` with ``R = ArrayPlacement.rotation`` (array -> site). The paper's
phi = pi/2 - el.

Noise model of a planar array (used by every filter here). A planar array observes only the
in-plane part ``u_xy`` of the direction, ``|u_xy| = cos el``; the DoA noise is close to
isotropic in ``u_xy`` with rms ``sigma_xy`` per axis. On the unit sphere this is a tangent
error of ``sigma_xy`` across the azimuth and ``sigma_xy / sin(el)`` along the elevation:
elevation near the array plane (a far drone at nearly the array's height) is poorly known,
which is why height must come from the dynamics, not from the elevation alone.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from aim_mav.config import ArrayPlacement
from aim_mav.records import DoaEstimate

__all__ = [
    "unit_from_az_el",
    "az_el_from_unit",
    "doa_unit_array",
    "tangent_basis",
    "ArrayPose",
    "poses_from_placements",
]


def unit_from_az_el(azimuth_rad: float | np.ndarray, elevation_rad: float | np.ndarray) -> np.ndarray:
    """Unit vector(s) [..., 3] from azimuth (CCW from x) and elevation (above the xy plane)."""
    if isinstance(azimuth_rad, float) and isinstance(elevation_rad, float):
        # one direction (every DoA of every window): the same products, scalar math
        ce = math.cos(elevation_rad)
        return np.array([ce * math.cos(azimuth_rad), ce * math.sin(azimuth_rad), math.sin(elevation_rad)])
    az = np.asarray(azimuth_rad, dtype=float)
    el = np.asarray(elevation_rad, dtype=float)
    ce = np.cos(el)
    return np.stack([ce * np.cos(az), ce * np.sin(az), np.sin(el)], axis=-1)


def az_el_from_unit(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(azimuth_rad, elevation_rad) of vectors [..., 3] (need not be unit)."""
    u = np.asarray(u, dtype=float)
    return np.arctan2(u[..., 1], u[..., 0]), np.arctan2(u[..., 2], np.hypot(u[..., 0], u[..., 1]))


def doa_unit_array(doa: DoaEstimate) -> np.ndarray:
    """The DoA as a unit vector in the array frame."""
    return unit_from_az_el(doa.azimuth_rad, doa.elevation_rad)


def tangent_basis(u_array: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tangent unit vectors at ``u`` (array frame): across azimuth, then along elevation.

    ``e_az = (-sin az, cos az, 0)``, ``e_el = (-sin el cos az, -sin el sin az, cos el)``;
    both are perpendicular to ``u`` and to each other. Overhead (``|u_xy| -> 0``) the
    azimuth is undefined and the array x-axis is used as the reference.
    """
    ux, uy, uz = (float(c) for c in u_array)
    rxy = float(np.hypot(ux, uy))
    if rxy < 1e-9:
        ca, sa = 1.0, 0.0
    else:
        ca, sa = ux / rxy, uy / rxy
    e_az = np.array([-sa, ca, 0.0])
    e_el = np.array([-uz * ca, -uz * sa, rxy])
    return e_az, e_el


class ArrayPose:
    """An array's pose as the filters use it: centre ``c`` (site, m), rotation ``R`` (array->site)."""

    __slots__ = ("id", "centre_m", "rotation", "normal_site")

    def __init__(self, placement: ArrayPlacement) -> None:
        self.id = placement.id
        self.centre_m = np.asarray(placement.position_m, dtype=float)
        self.rotation = np.asarray(placement.rotation, dtype=float)
        self.normal_site = self.rotation[:, 2].copy()

    def to_site(self, v_array: np.ndarray) -> np.ndarray:
        return self.rotation @ v_array

    def to_array(self, v_site: np.ndarray) -> np.ndarray:
        return self.rotation.T @ v_site

    def bearing_site(self, doa: DoaEstimate) -> np.ndarray:
        """Unit bearing in the site frame."""
        return self.rotation @ doa_unit_array(doa)

    def direction_to(self, point_site_m: np.ndarray) -> tuple[np.ndarray, float]:
        """(unit vector in the array frame, range m) from this array to a site point."""
        d = self.rotation.T @ (np.asarray(point_site_m, dtype=float) - self.centre_m)
        r = float(np.linalg.norm(d))
        return (d / r if r > 0 else np.array([0.0, 0.0, 1.0])), r


def poses_from_placements(arrays: Sequence[ArrayPlacement]) -> dict[str, ArrayPose]:
    return {a.id: ArrayPose(a) for a in arrays}
