"""The ceiling-image bearing model: behind an obstacle a floor array often hears the drone
only via the ceiling (image at z' = 2 z_c - z, same azimuth). The tracker learns the mirror
height while it knows its position and then uses those DoAs as full bearings on the image.

Figures when the tolerances were set (seed below): take-off aid only, 10 m square, LoS for
the first 14 s then only the ceiling image (sigma_xy 0.02) to the end: mean 3-D error in the
image stretch 0.42 m with the model, 4.7 m azimuth-only (range unobserved); mirror-height
state 4.29 m at the end (true 4.0; initialised at 3.79 from the first samples, taken while the
azimuth-only range drifts; with one array and no aid the mirror and the range trade off).
Random DoAs from 40 s on: 3.6 m with the model, 5.0 m without. Re-measured after later
tracker work (same flight, moved to synth.square_flight): 0.45 / 5.1 m, mirror 4.29 m;
random DoAs 3.6 / 5.3 m.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from aim_mav.config import load_drone
from aim_mav.records import DoaEstimate, Observation
from aim_mav.tracking import Aids
from aim_mav.tracking.aim_filter import AimFilter
from tests.tracking.synth import emission_point, one_array_run, placement, square_flight, track_errors

SEED = 20261217
CEILING_M = 4.0


def test_image_bearing_jacobian_matches_finite_differences():
    rot = placement("a", (0.0, 0.0, 0.05), yaw_deg=30.0).rotation
    c = np.array([1.0, -2.0, 0.05])
    x0 = np.array([6.0, 3.0, 1.4, 0.7, -0.4, 0.1])
    f = AimFilter(x0, np.eye(6), 0.0)
    _, hx, h, _ = f.image_bearing_terms(c, rot, np.array([0.0, 0.0, 1.0]), 0.03, 0.01, CEILING_M)
    # prediction: direction to the mirrored point
    q = x0[:3] + x0[3:] * 0.03
    q[2] = 2 * CEILING_M - q[2]
    d = rot.T @ (q - c)
    assert np.allclose(hx[:, 0], (d / np.linalg.norm(d))[:2], atol=1e-12)
    num = np.zeros((2, 6))
    for k in range(6):
        for s in (1, -1):
            xk = x0.copy()
            xk[k] += s * 1e-6
            g = AimFilter(xk, np.eye(6), 0.0)
            num[:, k] += s * g.image_bearing_terms(c, rot, np.zeros(3), 0.03, 0.01, CEILING_M)[1][:, 0] / 2e-6
    assert np.allclose(h[:, :6], num, atol=1e-6)


def _image_run(garbage: bool):
    """LoS until 14 s, then every DoA is the ceiling image (``garbage``: uniformly random from 40 s on)."""
    run, rng = one_array_run(square_flight(10.0, start=(2.0, 2.0, 0.3), leg_s=11.0, yaw_at_corners=False,
                                           hover_s=2.0, descend=False), SEED)
    arr = run.arrays[0]
    c = np.asarray(arr.position_m, float)
    for w, obs in enumerate(run.windows):
        ob = obs[0]
        if ob.doa is None or ob.t_s < 14.0:
            continue
        if garbage and ob.t_s >= 40.0:
            az, el = rng.uniform(-np.pi, np.pi), rng.uniform(0.0, 1.2)
        else:
            p = emission_point(run, w).copy()
            p[2] = 2 * CEILING_M - p[2]
            u = arr.rotation.T @ (p - c)
            u /= np.linalg.norm(u)
            uxy = u[:2] + rng.normal(0.0, 0.02, 2)
            az, el = float(np.arctan2(uxy[1], uxy[0])), float(np.arccos(min(np.linalg.norm(uxy), 1.0)))
        obs[0] = dataclasses.replace(ob, doa=DoaEstimate(azimuth_rad=float(az), elevation_rad=float(el), quality=0.3,
                                                         sharpness=3.0, residual_s=1e-6),
                                     level_db=ob.level_db - 10.0)
    return run, Aids(takeoff_m=(2.0, 2.0, 0.3))


def _track(run, aids, t0=15.0, **cfg):
    return track_errors(run, aids, after_s=t0, **cfg)


def test_ceiling_image_learned_and_used_as_a_full_bearing():
    run, aids = _image_run(garbage=False)
    trk, err = _track(run, aids)
    assert trk._filter.mirror_z is not None and abs(trk._filter.mirror_z - CEILING_M) < 0.4
    _, err_off = _track(run, aids, ceiling_model=False)
    assert err.mean() < 0.7
    assert err.mean() < 0.25 * err_off.mean()


def test_random_doas_do_not_pull_the_track_through_the_image_model():
    """Gating: DoAs that match no image (random) must not make the track worse than the
    azimuth-only handling does."""
    run, aids = _image_run(garbage=True)
    trk, err = _track(run, aids, t0=40.0)
    assert trk._filter.mirror_z is not None
    _, err_off = _track(run, aids, t0=40.0, ceiling_model=False)
    assert err.mean() < 1.2 * err_off.mean() + 0.1


def test_image_bearing_jacobian_of_the_mirror_state():
    rot = placement("a", (0.0, 0.0, 0.05)).rotation
    c = np.array([0.0, 0.0, 0.05])
    f = AimFilter(np.array([5.0, 2.0, 1.5, 0.0, 0.0, 0.0]), np.eye(6), 0.0, mirror=True)
    assert f.mirror_z is None
    f.init_mirror(CEILING_M, 0.5)
    _, hx, h, _ = f.image_bearing_terms(c, rot, np.zeros(3), 0.0, 0.01)
    g = f.copy()
    g.init_mirror(CEILING_M + 1e-6, 0.5)
    hx2 = g.image_bearing_terms(c, rot, np.zeros(3), 0.0, 0.01)[1]
    assert np.allclose(h[:, f.i_mirror], (hx2 - hx)[:, 0] / 1e-6, atol=1e-5)
    # the state form equals the fixed-height form at the same height
    assert np.allclose(hx, f.image_bearing_terms(c, rot, np.zeros(3), 0.0, 0.01, CEILING_M)[1])


def test_echo_delay_jacobian_matches_finite_differences():
    c = np.array([1.0, -2.0, 0.05])
    x0 = np.array([9.0, 6.0, 1.4, 0.7, -0.4, 0.1])
    f = AimFilter(x0, np.eye(6), 0.0, mirror=True)
    f.init_mirror(CEILING_M, 0.3)
    pred, h = f.echo_delay_terms(c)
    image = x0[:3] * np.array([1.0, 1.0, -1.0]) + np.array([0.0, 0.0, 2 * CEILING_M])
    assert abs(pred - (np.linalg.norm(image - c) - np.linalg.norm(x0[:3] - c))) < 1e-12
    num = np.zeros(f.n)
    for k in range(f.n):
        for s in (1, -1):
            g = f.copy()
            g.ekf.x[k, 0] += s * 1e-6
            num[k] += s * g.echo_delay_terms(c)[0] / 2e-6
    assert np.allclose(h[0], num, atol=1e-6) and h[0, 3:6].tolist() == [0.0, 0.0, 0.0]


def test_only_the_ceilings_echo_counts():
    """The ceiling's echo comes from the drone's azimuth and from higher up, as a plane wave;
    a wall's (another azimuth), one from the drone's own height, a scattered one, and any
    echo at an array not facing up are left out."""
    from aim_mav.records import EchoArrival
    from aim_mav.tracking import Tracker

    def delays(yaw_pitch, *echoes):
        arr = placement("a1", (0.0, 0.0, 0.05))
        if yaw_pitch:
            arr = dataclasses.replace(arr, pitch_deg=30.0)
        trk = Tracker([arr], load_drone("dji_mini2"), speed_of_sound_m_s=343.0)
        doa = DoaEstimate(azimuth_rad=np.radians(40.0), elevation_rad=np.radians(8.0), quality=0.9)
        ob = Observation(1.0, "a1", None, doa, echoes=tuple(echoes))
        return trk._ceiling_delays(trk.arrays["a1"], ob)

    u = np.array([np.cos(np.radians(40.0)), np.sin(np.radians(40.0))])
    ceiling = EchoArrival(0.009, tuple(0.85 * u), 1e-5, 0.2)
    assert delays(False, ceiling) == [0.009]
    wall = EchoArrival(0.004, tuple(-0.95 * u), 1e-5, 0.2)
    level = EchoArrival(0.005, tuple(0.97 * u), 1e-5, 0.2)
    scattered = EchoArrival(0.007, tuple(0.85 * u), 1e-4, 0.2)
    assert delays(False, wall, level, scattered, ceiling) == [0.009]
    assert delays(True, ceiling) == []


def test_the_ceiling_echo_gives_the_range_on_a_render(tmp_path):
    """The REAL front end on a rendered flight (the first 30 s of the turn flight, 18 m hall,
    5 m ceiling, no take-off point): the ceiling's echo delay, with the height learnt in
    flight, holds the range. Measured: mean error 0.19 m with, 0.35 m without,
    height 5.01 m (seed 4); seed 5: 0.16 / 0.28 m, 5.00 m."""
    from tests.tracking.test_real_render import _clip, _run
    from aim_mav.eval.metrics import position_errors_m

    rec, drone, windows, truth = _clip("turn_while_moving", 30.0, 4, tmp_path)
    err, mirror = {}, {}
    for on in (True, False):
        trk, ests, _ = _run(rec, drone, windows, ceiling_echo=on)
        t = np.array([e.t_s for e in ests])
        err[on] = position_errors_m(t, np.array([e.position_m for e in ests]), truth).mean()
        mirror[on] = trk._filter.mirror_z
    assert mirror[True] is not None and abs(mirror[True] - 5.0) < 0.1, mirror
    assert err[True] < 0.3 and err[True] < 0.75 * err[False], err
