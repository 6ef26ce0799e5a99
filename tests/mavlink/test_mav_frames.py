"""ENU <-> NED and geodetic conversion about the site origin."""

from __future__ import annotations

import numpy as np
import pytest

from aim_mav.mavlink.frames import cov_enu_to_ned, enu_to_geodetic, enu_to_ned, geodetic_to_enu, ned_to_enu


def test_enu_to_ned_axes():
    # east 1, north 2, up 3 -> north 2, east 1, down -3 (DESIGN.md: north = y, east = x, down = -z)
    np.testing.assert_array_equal(enu_to_ned([1.0, 2.0, 3.0]), [2.0, 1.0, -3.0])
    np.testing.assert_array_equal(ned_to_enu(enu_to_ned([1.0, 2.0, 3.0])), [1.0, 2.0, 3.0])


def test_covariance_rotation_swaps_variances_and_flips_cross_terms(rng):
    a = rng.normal(size=(3, 3))
    c = a @ a.T
    n = cov_enu_to_ned(c)
    assert n[0, 0] == pytest.approx(c[1, 1])   # var(north) = var(y)
    assert n[1, 1] == pytest.approx(c[0, 0])   # var(east) = var(x)
    assert n[2, 2] == pytest.approx(c[2, 2])
    assert n[0, 2] == pytest.approx(-c[1, 2])  # cov(north, down) = -cov(y, z)
    # the same as transforming samples
    x = rng.multivariate_normal(np.zeros(3), c, size=200_000)
    np.testing.assert_allclose(np.cov(enu_to_ned(x).T), n, atol=0.05 * np.abs(c).max())


def test_covariance_bad_shape():
    with pytest.raises(ValueError, match=r"must be \(3, 3\) or \(6, 6\)"):
        cov_enu_to_ned(np.eye(4))


def test_geodetic_round_trip_and_scale(origin):
    lat, lon, alt = enu_to_geodetic((0.0, 100.0, 0.0), origin)  # 100 m north
    assert lon == pytest.approx(origin.lon_deg, abs=1e-9)
    assert (lat - origin.lat_deg) * 111_195 == pytest.approx(100.0, rel=0.01)  # ~111 km per degree
    assert alt == pytest.approx(origin.alt_m, abs=0.01)
    p = (12.3, -45.6, 7.8)
    back = geodetic_to_enu(*enu_to_geodetic(p, origin), origin)
    np.testing.assert_allclose(back, p, atol=1e-6)
