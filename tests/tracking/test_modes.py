"""Paper mode (Algorithm 1) against the default mode; aids; the yaw hypotheses of Algorithm 1."""

from __future__ import annotations

import math

import numpy as np

from aim_mav.config import load_drone
from aim_mav.tracking import Aids, TrackerConfig
from aim_mav.tracking.geometry import ArrayPose
from aim_mav.tracking.paper_filter import PaperFilter
from tests.tracking.synth import placement
from tests.tracking.test_tracker import errors, run_tracker, takeoff


def test_paper_mode_runs_and_default_is_better(square_one_array):
    run = square_one_array
    _, aim = run_tracker(run, aids=takeoff(run))
    trk, paper = run_tracker(run, mode="paper", aids=takeoff(run))
    e_aim, e_paper = errors(run, aim), errors(run, paper)
    assert len(e_paper) == len(run.windows)       # one estimate per update in paper mode too
    assert np.isfinite(e_paper).all()
    assert e_aim.mean() <= 1.1 * e_paper.mean()   # measured: aim 0.21 m, paper 4.8 m (5.2 at a 0.8 s motion window)
    assert trk.summary().mode == "paper"


def test_altitude_aid_and_route_aid_help(square_one_array):
    run = square_one_array
    base = errors(run, run_tracker(run, aids=takeoff(run))[1]).mean()
    alt = (run.truth.t_s, run.truth.pos_m[:, 2])
    e_alt = errors(run, run_tracker(run, aids=Aids(altitude_source=alt))[1])
    assert e_alt.mean() < 0.5                     # measured ~0.17 m, without any take-off point
    route = np.array([[1, 1, 0.3], [1, 1, 1.5], [11, 1, 1.5], [11, 11, 1.5], [1, 11, 1.5], [1, 1, 1.5]], float)
    tk = takeoff(run).takeoff_m
    e_route = errors(run, run_tracker(run, aids=Aids(takeoff_m=tk, route_m=route))[1])
    assert e_route.mean() < 0.5 * base            # measured ~0.08 m vs ~0.39 m
    # a callable altitude source that knows nothing (nan) changes nothing and does not crash
    e_nan = errors(run, run_tracker(run, aids=Aids(takeoff_m=tk, altitude_source=lambda t: float("nan")))[1])
    assert abs(e_nan.mean() - base) < 1e-9


def test_algorithm1_yaw_hypotheses_cached_in_nlos_and_resolved_in_los():
    """Heading east; a 90 deg yaw of unknown sign in NLoS; 5 m flown in NLoS; LoS returns north."""
    drone = load_drone("dji_mini2")
    pf = PaperFilter(np.array([0.0, 0.0, 1.5]), np.eye(3) * 0.01, 0.0, drone, TrackerConfig())
    pf.hyps[0].heading_rad = 0.0
    t, dt = 0.0, 0.05
    kw = dict(heard=True, a_z_m_s2=0.0, accel_m_s2=0.0, c_m_s=343.0)

    def step(motion, speed=0.0, yaw=0.0, los=()):
        nonlocal t
        t += dt
        return pf.step(t, motion=motion, speed_m_s=speed, yaw_abs_rad=yaw, los=list(los), t_h=t, **kw)

    for k in range(40):
        step("yaw", yaw=math.radians(90.0) * (k + 1) / 40)
    step("hover", yaw=math.radians(90.0))
    assert len(pf.hyps) == 2
    assert sorted(round(math.degrees(h.heading_rad)) for h in pf.hyps) == [-90, 90]
    for _ in range(100):                          # 5 s at 1 m/s, NLoS: both hypotheses dead-reckon
        step("horizontal", speed=1.0)
    ys = sorted(float(h.kf.x[1, 0]) for h in pf.hyps)
    assert ys[0] < -4.5 and ys[1] > 4.5
    before = pf.position.copy()
    arr = ArrayPose(placement("a1", (-3.0, 0.0, 0.0)))
    truth = np.array([0.0, 5.0, 1.5])
    u = arr.to_array(truth - arr.centre_m)
    u /= np.linalg.norm(u)
    swapped = False
    for _ in range(5):
        swapped |= step("hover", los=[(arr, u, 0.01)])
    assert len(pf.hyps) == 1
    assert np.linalg.norm(pf.position - truth) < 0.5
    assert swapped == (before[1] < 0)             # the output jumped iff the wrong one was reported


def test_algorithm1_no_lockout_below_the_array_plane():
    """Take-off from the floor (z = 0) beside a floor array (z = 0.05), with a wrong-signed
    acoustic climb (a_z < 0 while the drone climbs to 1.5 m): the state must stay on the
    array's open side, coordinates must keep coming, and the height must follow the DoA."""
    drone = load_drone("dji_mini2")
    arr = ArrayPose(placement("a1", (9.0, 0.8, 0.05)))
    start = np.array([4.0, 4.0, 0.0])
    pf = PaperFilter(start, np.eye(3) * 0.01, 0.0, drone, TrackerConfig(), poses=[arr])
    t, dt = 0.0, 0.05
    sxy = 0.01

    def unit(p):
        u = arr.to_array(p - arr.centre_m)
        return u / np.linalg.norm(u)

    def step(motion, p, a_z=0.0):
        nonlocal t
        t += dt
        u = unit(p)
        los = [(arr, u, sxy)] if u[2] > 0.0 else []
        pf.step(t, motion=motion, heard=True, a_z_m_s2=a_z, speed_m_s=0.0, accel_m_s2=0.0,
                yaw_abs_rad=0.0, los=los, t_h=t, c_m_s=343.0)
        return float(arr.normal_site @ (pf.position - arr.centre_m))

    heights = [step("hover", start) for _ in range(20)]
    for k in range(60):                           # 3 s climb to 1.5 m, climb estimate wrong-signed
        heights.append(step("vertical", start + np.array([0.0, 0.0, 1.5 * (k + 1) / 60]), a_z=-1.0))
    top = start + np.array([0.0, 0.0, 1.5])
    heights += [step("hover", top) for _ in range(40)]
    assert min(heights) >= pf.h_min_m - 1e-9      # never behind (or on) the array plane
    err = np.abs(pf.position - top)
    assert err[2] < 0.2 and np.hypot(err[0], err[1]) < 0.5, pf.position   # measured 0.09 m, 0.35 m


def test_algorithm1_several_arrays_correct_a_wrong_cached_height():
    """A hover at 2 m seen by four arrays in LoS, the state 3 m too high with a small sigma
    (what paper mode brought back from a deaf stretch on a warehouse render). Each array's
    coordinate S = c + h q takes h from the state in a hover; weighed at the state's own
    sigma, all four sat at the wrong height and agreed with it (the height fell 0.04 m/s).
    With three rays or more their intersection must place the drone."""
    drone = load_drone("dji_mini2")
    arrays = [ArrayPose(placement(f"a{k}", xy + (0.05,))) for k, xy in
              enumerate([(0.0, 0.0), (12.0, 0.0), (12.0, 12.0), (0.0, 12.0)], start=1)]
    truth = np.array([5.0, 7.0, 2.0])
    pf = PaperFilter(truth + np.array([0.0, 0.0, 3.0]), np.eye(3) * 0.01, 0.0, drone, TrackerConfig(), poses=arrays)
    rng = np.random.default_rng(3)
    sxy = 0.01
    t = 0.0
    for _ in range(100):                          # 5 s
        t += 0.05
        los = []
        for arr in arrays:
            u = arr.to_array(truth - arr.centre_m)
            u = u / np.linalg.norm(u) + rng.normal(0.0, sxy, 3) * np.array([1.0, 1.0, 0.0])
            los.append((arr, u / np.linalg.norm(u), sxy))
        pf.step(t, motion="hover", heard=True, a_z_m_s2=0.0, speed_m_s=0.0, accel_m_s2=0.0,
                yaw_abs_rad=0.0, los=los, t_h=t, c_m_s=343.0)
    assert np.linalg.norm(pf.position - truth) < 0.3, pf.position    # measured 0.06 m (2.37 before)
