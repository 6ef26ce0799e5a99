"""IQR, triangulation, height (eqs. 5/6) and dynamics (eqs. 1/3/4) on exact and seeded data."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aim_mav.config import load_drone
from aim_mav.records import BpfEstimate
from aim_mav.tracking.dynamics import (
    G_M_S2, SpeedIntegrator, ThrustCalibration, YawIntegrator, horizontal_accel_m_s2, steady_speed_m_s,
    sum_f2_hz2, tilt_rad, vertical_accel_m_s2, yaw_accel_rad_s2,
)
from aim_mav.tracking.errors import TrackingError
from aim_mav.tracking.height import height_horizontal, height_vertical
from aim_mav.tracking.iqr import circular_mean, iqr_inliers, iqr_mean, iqr_smooth_series, wrap_pi
from aim_mav.tracking.triangulation import triangulate


# ---------------------------------------------------------------- IQR
def test_iqr_removes_injected_outliers(rng):
    x = rng.normal(1.0, 0.01, 200)
    bad = rng.choice(200, 12, replace=False)
    x[bad] += rng.choice([-1, 1], 12) * rng.uniform(0.2, 2.0, 12)
    keep = iqr_inliers(x)
    assert not keep[bad].any()                       # every injected outlier removed
    assert keep.sum() >= 200 - 12 - 4                # at most a handful of good samples lost
    assert abs(iqr_mean(x) - 1.0) < 0.003


def test_iqr_circular_handles_wrap(rng):
    a = wrap_pi(np.pi + rng.normal(0.0, 0.01, 100))  # straddles +-pi
    a[[3, 50, 77]] = [0.0, 0.5, -1.0]
    keep = iqr_inliers(a, circular=True)
    assert not keep[[3, 50, 77]].any()
    assert keep.sum() >= 95
    m = iqr_mean(a, circular=True)
    assert abs(wrap_pi(m - np.pi)) < 0.005
    # a linear IQR on the same data would throw away half of the good samples
    assert iqr_inliers(a).sum() < 90 or abs(circular_mean(a[iqr_inliers(a)]) - np.pi) > 0.0


def test_iqr_smooth_series_causal_and_bad_window():
    x = np.r_[np.zeros(10), 5.0, np.zeros(10)]
    s, inl = iqr_smooth_series(x, 7)
    assert not inl[10]
    assert np.allclose(s[11:], 0.0)
    with pytest.raises(TrackingError, match="window=0 must be >= 1"):
        iqr_smooth_series(x, 0)


# ---------------------------------------------------------------- triangulation
def test_triangulation_exact_three_bearings_within_1mm():
    p = np.array([3.2, -1.7, 2.4])
    o = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.5], [4.0, 9.0, 1.0]])
    d = p - o
    tri = triangulate(o, d)
    assert np.linalg.norm(tri.point_m - p) < 1e-3
    assert tri.residual_m < 1e-6
    assert tri.n_lines == 3


def test_triangulation_noisy_covariance_is_honest(rng):
    p = np.array([5.0, 5.0, 1.5])
    o = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 10.0, 0.0], [10.0, 10.0, 0.0]])
    sig = np.radians(1.0)
    errs, sds = [], []
    for _ in range(200):
        d = (p - o) / np.linalg.norm(p - o, axis=1)[:, None] + rng.normal(0, sig, (4, 3))
        t = triangulate(o, d, sigma_rad=sig)
        errs.append(t.point_m - p)
        sds.append(np.sqrt(np.diag(t.covariance)))
    rms = np.sqrt(np.mean(np.square(errs), axis=0))
    pred = np.mean(sds, axis=0)
    assert np.all(rms < 1.6 * pred) and np.all(rms > 0.6 * pred)


def test_triangulation_errors():
    o = np.zeros((2, 3))
    with pytest.raises(TrackingError, match="at least 2 bearing lines"):
        triangulate(o[:1], np.ones((1, 3)))
    with pytest.raises(TrackingError, match=r"shape \(k, 3\)"):
        triangulate(np.zeros((2, 2)), np.ones((2, 2)))
    with pytest.raises(TrackingError, match="parallel"):
        triangulate(np.array([[0, 0, 0], [0, 0, 0.0]]), np.array([[1, 0, 0], [1, 0, 0.0]]))
    with pytest.raises(TrackingError, match="zero length"):
        triangulate(np.array([[0, 0, 0], [1, 0, 0.0]]), np.array([[0, 0, 0], [1, 1, 0.0]]))


# ---------------------------------------------------------------- height
def _u(p):
    p = np.asarray(p, float)
    return p / np.linalg.norm(p)


def test_height_eq6_exact_and_variance(rng):
    x, y, h = 3.0, 2.0, 1.2
    u1, u2 = _u([x, y, h]), _u([x, y, h + 0.8])
    est = height_vertical(u1, u2, 0.8, sigma_xy=0.0)
    assert abs(est.h_m - h) < 1e-9
    sig = 0.01
    est = height_vertical(u1, u2, 0.8, sigma_xy=sig)
    samples = []
    for _ in range(400):
        n1 = u1.copy(); n1[:2] += rng.normal(0, sig, 2); n1[2] = np.sqrt(1 - (n1[:2] ** 2).sum())
        n2 = u2.copy(); n2[:2] += rng.normal(0, sig, 2); n2[2] = np.sqrt(1 - (n2[:2] ** 2).sum())
        samples.append(height_vertical(n1, n2, 0.8, sigma_xy=sig).h_m)
    samples = np.array(samples)
    assert np.isfinite(samples).mean() > 0.9      # a few draws fall below the 3-sigma motion guard
    emp = np.nanstd(samples)
    assert 0.6 * est.sigma_m < emp < 1.6 * est.sigma_m
    # ill-conditioned: overhead drone / barely moving DoA -> huge variance
    far = height_vertical(_u([30.0, 0, 1.0]), _u([30.0, 0, 1.05]), 0.05, sigma_xy=sig)
    assert not far.valid or far.sigma_m > 10 * est.sigma_m
    # barely moving DoA (below the 3-sigma guard): refused rather than biased
    tiny = height_vertical(_u([3.0, 2.0, 1.2]), _u([3.0, 2.0, 1.21]), 0.01, sigma_xy=sig)
    assert not tiny.valid
    assert not height_vertical(_u([0, 0, 1.0]), _u([0, 0, 2.0]), 1.0, sigma_xy=sig).valid


def test_height_eq5_exact():
    h = 1.7
    p1, p2 = np.array([2.0, 1.0, h]), np.array([3.5, 2.0, h])
    est = height_horizontal(_u(p1), _u(p2), float(np.linalg.norm(p2 - p1)), sigma_xy=0.01)
    assert abs(est.h_m - h) < 1e-9
    assert est.valid and est.sigma_m > 0


# ---------------------------------------------------------------- dynamics
DRONE = load_drone("dji_mini2")


def test_vertical_accel_eq4_corrected():
    s_h = 4 * 330.0**2
    # 10 % more sum F^2 -> g/10 up, at rest
    assert abs(vertical_accel_m_s2(1.1 * s_h, s_h, 0.0, DRONE) - 0.1 * G_M_S2) < 1e-9
    # drag opposes motion
    a = vertical_accel_m_s2(s_h, s_h, 1.0, DRONE)
    assert abs(a + DRONE.drag_v_n_s2_m2 / DRONE.mass_kg) < 1e-12


def test_horizontal_eq3_corrected():
    s_h = 4 * 330.0**2
    gamma = math.radians(10.0)
    s = s_h / math.cos(gamma)
    assert abs(tilt_rad(s, s_h) - gamma) < 1e-9
    assert abs(horizontal_accel_m_s2(s, s_h, 0.0, DRONE) - G_M_S2 * math.tan(gamma)) < 1e-9
    v = steady_speed_m_s(gamma, DRONE)
    assert abs(horizontal_accel_m_s2(s, s_h, v, DRONE)) < 1e-9
    assert tilt_rad(0.9 * s_h, s_h) == 0.0


def test_sum_f2_and_thrust_calibration():
    assert sum_f2_hz2(BpfEstimate(330.0, (320.0, 340.0)), 4) == pytest.approx(2 * 320**2 + 2 * 340**2)
    assert sum_f2_hz2(BpfEstimate(330.0, ()), 4) == pytest.approx(4 * 330**2)
    assert math.isnan(sum_f2_hz2(None, 4))
    cal = ThrustCalibration(DRONE, min_windows=5)
    assert not cal.calibrated
    for _ in range(5):
        cal.add_hover(4 * 332.0**2)
    assert cal.calibrated
    assert cal.s_hover_hz2 == pytest.approx(4 * 332.0**2)
    assert cal.thrust_constant * cal.s_hover_hz2 == pytest.approx(DRONE.mass_kg * G_M_S2)


def test_yaw_eq1_and_integrator():
    kt = DRONE.thrust_constant
    beta = 1.5
    diff = DRONE.inertia_zz_kg_m2 * beta / (DRONE.torque_to_thrust_m * kt)   # sum_A - sum_B
    s = 4 * 328.0**2
    fa, fb = math.sqrt((s + diff) / 4), math.sqrt((s - diff) / 4)
    b = yaw_accel_rad_s2(BpfEstimate(328.0, (fb, fa)), DRONE, kt)
    assert abs(b - beta) < 1e-6
    yi = YawIntegrator()
    dt, T = 0.05, 2.0
    for k in range(int(T / dt)):
        if k == int(T / dt) // 2:
            yi.step(0.0, 0.0, dt)        # the families cross: one merged peak
        else:
            yi.step(beta, 8.0, dt)
    assert abs(yi.angle_rad - beta * T**2 / 4) < 0.15 * beta * T**2 / 4


def test_speed_integrator_accel_cruise_brake():
    si = SpeedIntegrator(DRONE)
    dt = 0.05
    g1 = math.atan(1.0 / G_M_S2)   # 1 m/s^2
    for _ in range(20):
        si.step(g1, dt)
    assert 0.85 < si.speed_m_s < 1.05
    for _ in range(40):
        si.step(0.0, dt)
    for _ in range(20):
        si.step(g1, dt)
    assert si.speed_m_s < 0.1


def test_triangulate_window_from_observations():
    from aim_mav.records import DoaEstimate, Observation
    from aim_mav.tracking import triangulate_window
    from aim_mav.tracking.geometry import az_el_from_unit
    from tests.tracking.synth import placement

    arrays = [placement("a", (0.0, 0.0, 0.0)), placement("b", (8.0, 0.0, 0.0), yaw_deg=90.0),
              placement("c", (0.0, 8.0, 0.5), yaw_deg=-30.0)]
    p = np.array([3.0, 4.0, 1.5])
    obs = []
    for a in arrays:
        u = a.rotation.T @ (p - np.asarray(a.position_m))
        az, el = az_el_from_unit(u)
        obs.append(Observation(0.0, a.id, None, DoaEstimate(float(az), float(el), 0.9)))
    tri = triangulate_window(arrays, obs)
    assert tri is not None and np.linalg.norm(tri.point_m - p) < 1e-3
    assert triangulate_window(arrays, obs[:1]) is None          # one bearing: no intersection
    with pytest.raises(TrackingError, match="unknown array id 'zz'"):
        triangulate_window(arrays[:1], [Observation(0.0, "zz", None, DoaEstimate(0.0, 0.5, 0.9))])


def test_thrust_calibration_median_follows_every_hover_window(rng):
    # s_hover_hz2 is cached between add_hover calls: it must still be the median of all of them
    cal = ThrustCalibration(DRONE, min_windows=5, window=20)
    s_h = 4 * 332.0**2
    added = []
    for _ in range(40):
        s = s_h * (1.0 + rng.normal(0.0, 0.004))
        before = len(added)
        if cal.calibrated and abs(s / cal.s_hover_hz2 - 1.0) > 0.02:
            continue
        cal.add_hover(s)
        added.append(s)
        assert len(added) == before + 1
        if cal.calibrated:
            assert cal.s_hover_hz2 == float(np.median(added[-20:]))


# ---------------------------------------------------------------- filter plumbing
def test_ekf_update_terms_is_filterpys_update_bit_for_bit(rng):
    from filterpy.kalman import ExtendedKalmanFilter

    from aim_mav.tracking.aim_filter import _Ekf

    n = 9
    for dim_z in (1, 2, 3):
        for _ in range(20):
            a = rng.normal(size=(n, n))
            p = a @ a.T + 0.1 * np.eye(n)
            x = rng.normal(size=(n, 1))
            h = rng.normal(size=(dim_z, n))
            hx = h @ x + rng.normal(0.0, 0.01, (dim_z, 1))
            z = hx + rng.normal(0.0, 0.5, (dim_z, 1))
            r = np.diag(rng.uniform(0.01, 1.0, dim_z))
            ref = ExtendedKalmanFilter(dim_x=n, dim_z=dim_z)
            ref.x, ref.P = x.copy(), p.copy()
            ref.update(z, HJacobian=lambda _x: h, Hx=lambda _x: hx, R=r)
            ours = _Ekf(dim_x=n, dim_z=dim_z)
            ours.x, ours.P = x.copy(), p.copy()
            d2 = ours.update_terms(z, hx, h, r, gate=math.inf)
            assert np.array_equal(ours.x, ref.x) and np.array_equal(ours.P, ref.P)
            y = z - hx
            s = h @ p @ h.T + r
            assert d2 == pytest.approx(float((y.T @ np.linalg.solve(s, y))[0, 0]), rel=1e-9)
            # outside the gate: d2 returned, state untouched
            gated = _Ekf(dim_x=n, dim_z=dim_z)
            gated.x, gated.P = x.copy(), p.copy()
            assert gated.update_terms(z, hx, h, r, gate=0.5 * d2) == pytest.approx(d2, rel=1e-12)
            assert np.array_equal(gated.x, x) and np.array_equal(gated.P, p)
    # a singular innovation covariance is an infinite distance, never an update
    sing = _Ekf(dim_x=2, dim_z=2)
    sing.x, sing.P = np.zeros((2, 1)), np.zeros((2, 2))
    assert sing.update_terms(np.ones((2, 1)), np.zeros((2, 1)), np.eye(2), np.zeros((2, 2)), gate=16.0) == math.inf
    assert np.array_equal(sing.x, np.zeros((2, 1)))


def test_running_median_is_numpys_median_of_the_window(rng):
    from aim_mav.tracking.tracker import _RunningMedian

    m = _RunningMedian(7)
    xs = list(np.round(rng.uniform(0.0, 3.0, 60), 1))      # rounded: many ties
    for k, x in enumerate(xs):
        assert m.add(float(x)) == float(np.median(xs[max(0, k - 6) : k + 1]))


def test_doa_window_stats_trend_outliers_and_fences(rng):
    from aim_mav.tracking.doa_window import DoaHistory
    from aim_mav.tracking.geometry import unit_from_az_el

    sigma = 0.012
    rate = 0.2                                         # rad/s across azimuth, at 20 deg elevation
    el0 = math.radians(20.0)
    h = DoaHistory(64)
    t = np.arange(16) * 0.05
    bad = {4, 11}
    for k, tk in enumerate(t):
        az = 3.1 + rate * tk / math.cos(el0) + rng.normal(0.0, 0.2 * sigma)   # straddles +-pi
        el = el0 + rng.normal(0.0, 0.2 * sigma)
        if k in bad:
            az += 0.5                                  # a reflection's azimuth
        h.push(float(tk), unit_from_az_el(az, el), 1.0, 0.5, 60.0 + k)
    s = h.stats(0.8, float(t[-1]), sigma)
    assert s is not None and s.n == 14
    assert s.outlier_frac == pytest.approx(2 / 16)
    assert s.rate_az_rad_s == pytest.approx(rate, rel=0.05)
    assert s.rate_el_rad_s < 0.02
    assert s.chi2_az > 100.0
    assert s.median_level_db == pytest.approx(67.5)
    az_end = 3.1 + rate * t[-1] / math.cos(el0)
    assert float(s.smoothed_unit @ unit_from_az_el(az_end - 3 * 0.05 * rate / math.cos(el0), el0)) > math.cos(0.01)
    # the fences: the next DoA along the trend is in, the reflection's azimuth is out
    assert h.is_inlier(unit_from_az_el(az_end + 0.05 * rate / math.cos(el0), el0))
    assert not h.is_inlier(unit_from_az_el(az_end + 0.5, el0))


def test_scalar_helpers_match_numpy(rng):
    from aim_mav.tracking.geometry import unit_from_az_el
    from aim_mav.tracking.tracker import TrackerConfig, _interp_scalar

    tab = np.asarray(TrackerConfig().el_bias_table_deg)
    xp, fp = tab[:, 0].tolist(), tab[:, 1].tolist()
    for x in np.concatenate([rng.uniform(-10.0, 80.0, 2000), tab[:, 0]]):
        assert _interp_scalar(float(x), xp, fp) == float(np.interp(x, tab[:, 0], tab[:, 1], left=0.0, right=0.0))
    az, el = rng.uniform(-np.pi, np.pi, 200), rng.uniform(-1.5, 1.5, 200)
    many = unit_from_az_el(az, el)
    one = np.array([unit_from_az_el(float(a), float(e)) for a, e in zip(az, el)])
    assert np.max(np.abs(one - many)) < 1e-15
    assert np.allclose(np.linalg.norm(one, axis=1), 1.0, atol=1e-15)


def test_filterpy_is_imported_without_scipy_stats_and_stays_whole():
    """aim_mav.tracking imports filterpy.kalman with a stand-in filterpy.stats (0.5 s of
    scipy.stats at every start); afterwards filterpy.stats is the real module and the
    filters' logpdf gives what it gives."""
    import subprocess
    import sys

    code = (
        "import sys, numpy as np, aim_mav.tracking\n"
        "assert 'scipy.stats' not in sys.modules and 'filterpy.stats' not in sys.modules\n"
        "from filterpy.kalman import EKF\n"
        "import filterpy.stats\n"
        "assert hasattr(filterpy.stats, 'multivariate_gaussian')\n"
        "x, m, c = np.array([0.1, 0.2]), np.zeros(2), np.array([[1.0, 0.2], [0.2, 2.0]])\n"
        "assert EKF.logpdf(x, m, c) == filterpy.stats.logpdf(x, m, c)\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_bias_sensitivity_is_what_a_doa_bias_does_to_the_estimate():
    """``d x / d b`` (AimFilter.track_biases), carried through predictions, bearing updates
    and a zero-velocity update, equals the difference a small steady bias of one array's
    azimuth or elevation makes to the estimate itself (to the bias squared)."""
    from aim_mav.tracking.aim_filter import AimFilter, doa_bias_jacobian
    from aim_mav.tracking.geometry import unit_from_az_el

    drone = np.array([4.0, 6.0, 1.5])
    arrays = [(np.array([0.0, 0.0, 0.05]), np.eye(3)), (np.array([12.0, 1.0, 0.05]), np.eye(3))]

    def hover(bias_rad: np.ndarray) -> AimFilter:
        f = AimFilter(np.r_[drone + [0.8, -0.5, 0.3], 0.0, 0.0, 0.0], np.eye(6), 0.0)
        f.track_biases(4)
        for w in range(1, 61):
            f.predict(0.05 * w, q_h=0.1, q_v=0.1, q_level=0.0)
            for k, (c, rot) in enumerate(arrays):
                d = drone - c
                az = math.atan2(d[1], d[0]) + bias_rad[2 * k]
                el = math.atan2(d[2], math.hypot(d[0], d[1])) + bias_rad[2 * k + 1]
                u = unit_from_az_el(az, el)
                z, hx, h, rr = f.bearing_terms(c, rot, u, 0.0, 0.01)
                f.update_terms(z, hx, h, rr, bias=(2 * k, doa_bias_jacobian(u)))
            f.zero_velocity((0, 1, 2), 0.05)
        return f

    plain = hover(np.zeros(4))
    s = plain.bias_sensitivity[:3]
    assert np.abs(s).max() > 1.0        # metres per radian: the biases do move this hover
    for col in range(4):
        b = np.zeros(4)
        b[col] = math.radians(0.2)
        moved = hover(b).position - plain.position
        assert np.allclose(moved, s[:, col] * b[col], atol=0.02 * np.linalg.norm(moved) + 1e-4), (col, moved, s[:, col] * b[col])
