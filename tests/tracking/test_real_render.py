"""The tracker on REAL simulator renders through the REAL front end (short clips).

The synthetic observations of ``synth.py`` have none of what made the first tracker fail
on renders: the ceiling reflection's elevation bias, one BPF peak family in forward flight
(the front/back split is ~1.5 % at 1 m/s), reflected levels. These clips are rendered once
per module (a few seconds of audio each) and observed with :func:`aim_mav.frontend.observe`.
Bounds: measured on seeds 3-5 with margin (see the comments).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from aim_mav.audio import open_recording
from aim_mav.config import load_drone
from aim_mav.eval.metrics import position_errors_m
from aim_mav.formats import read_truth
from aim_mav.frontend import observe
from aim_mav.sim import load_scenario, render
from aim_mav.tracking import Tracker, TrackerConfig, aids_from_manifest

SCENARIOS = Path(__file__).resolve().parents[2] / "params" / "scenarios" / "paper"


def _clip(name: str, duration_s: float, seed: int, out: Path):
    return _observed(dataclasses.replace(load_scenario(SCENARIOS / f"{name}.yaml"), duration_s=duration_s), seed, out)


def _observed(scn, seed: int, out: Path):
    """``scn`` rendered into ``out`` and observed: (recording, drone, [(t, observations)], truth)."""
    manifest = render(scn, out, seed=seed)
    rec = open_recording(manifest)
    drone = rec.manifest.drone or load_drone("dji_mini2")
    windows = [(t, obs) for t, obs in observe(rec, drone=drone)]
    return rec, drone, windows, read_truth(rec.manifest.truth_csv)


def _run(rec, drone, windows, *, mode: str = "aim", **config):
    m = rec.manifest
    trk = Tracker([a.placement for a in m.arrays], drone, speed_of_sound_m_s=m.speed_of_sound_m_s, mode=mode,
                  aids=aids_from_manifest(m), config=TrackerConfig(**config))
    ests, los = [], []
    for t, obs in windows:
        e = trk.update(t, obs)
        if e is not None:
            ests.append(e)
            los.append(trk.los_by_array())
    return trk, ests, los


@pytest.fixture(scope="module")
def square_clip(tmp_path_factory):
    # take-off, climb to 1.5 m, and the first 8 s of the south leg of the 10 m square
    return _clip("square_10m_los", 16.0, 3, tmp_path_factory.mktemp("square"))


@pytest.fixture(scope="module")
def turn_clip(tmp_path_factory):
    # hover, then 6 m east at 1 m/s while yawing 90 deg; no take-off point, no route
    return _clip("turn_while_moving", 9.0, 4, tmp_path_factory.mktemp("turn"))


@pytest.fixture(scope="module")
def climb_clip(tmp_path_factory):
    # take-off to 1 m, then 6 m east while climbing 1.5 m (1.2 m/s), hover at the top
    return _clip("climb_while_moving", 16.0, 3, tmp_path_factory.mktemp("climb"))


@pytest.fixture(scope="module")
def small_square_clip(tmp_path_factory):
    # take-off to 1.5 m at 0.5 m/s, 5.6 m from the array, and the hover at the top
    return _clip("square_05m_los", 9.5, 3, tmp_path_factory.mktemp("small_square"))


def test_square_clip_follows_the_drone(square_clip):
    rec, drone, windows, truth = square_clip
    trk, ests, los = _run(rec, drone, windows)
    t = np.array([e.t_s for e in ests])
    err = position_errors_m(t, np.array([e.position_m for e in ests]), truth)
    # measured mean 0.17 m, p90 0.29 m (seed 3); seed 4: 0.22 / 0.43 m
    assert err.mean() < 0.45, err.mean()
    assert np.percentile(err, 90) < 0.8
    # LoS site: every window's decision is LoS
    assert np.mean([d["a1"] for d in los]) > 0.95
    # the forward leg shows mostly ONE BPF family; the azimuth trend must still call it horizontal
    mot = np.array([e.motion for e in ests])
    true_mot = np.asarray(truth.motion_at(t))
    horiz = true_mot == "horizontal"
    assert horiz.sum() > 60
    # measured 82 % (seeds 3, 4; the rest is the hysteresis at the leg's start); pure Table 1: ~25 %
    assert np.mean(mot[horiz] == "horizontal") > 0.7


def test_turn_clip_holds_height_and_range(turn_clip):
    rec, drone, windows, truth = turn_clip
    trk, ests, los = _run(rec, drone, windows)
    t = np.array([e.t_s for e in ests])
    p = np.array([e.position_m for e in ests])
    err = position_errors_m(t, p, truth)
    # without the height hold the track slid down its line of sight (height 1.5 -> 0.6 m,
    # error > 2.5 m within a second of the fix); measured mean 0.19 m, height error <= 0.05 m
    # (seeds 4, 5)
    assert err.mean() < 0.5, err.mean()
    assert np.abs(p[:, 2] - truth.position_at(t)[:, 2]).max() < 0.4


def test_climb_clip_lets_a_level_leg_climb(climb_clip):
    """A leg that climbs while it moves, held level, slides down its line of sight: the
    level then keeps disagreeing with spherical spreading, which releases the height and
    lets it follow the bearings and the level (``level_climb``)."""
    rec, drone, windows, truth = climb_clip
    errs = {}
    for on in (True, False):
        trk, ests, _ = _run(rec, drone, windows, level_climb=on)
        t = np.array([e.t_s for e in ests])
        err = position_errors_m(t, np.array([e.position_m for e in ests]), truth)
        errs[on] = err[t > 7.0].mean()                     # from the start of the climbing leg
    # measured after 7 s: 0.50 m with, 1.11 m without (seed 3); seeds 4, 5: 0.41 / 1.02, 0.42 / 0.99
    # (hold released at 0.8 dB; at 1.0 dB: 0.62 / 1.13, 0.48 / 1.03, 0.56 / 1.01)
    assert errs[True] < 0.9, errs
    assert errs[True] < 0.75 * errs[False], errs


def test_paper_mode_reads_a_nearby_take_off_as_vertical(small_square_clip):
    """Paper mode has no thrust hint: Table 1 alone decides whether the take-off is
    vertical, and hover zeroes the eq. 4 integrator. Seen from 5.6 m, the elevation moves
    ~4 deg in the default mode's 0.8 s window, within a planar array's elevation scatter near
    the horizon; over ``paper_motion_window_s`` (1.6 s) the trend stands out."""
    rec, drone, windows, truth = small_square_clip
    out = {}
    for w in (1.6, 0.8):
        trk, ests, _ = _run(rec, drone, windows, mode="paper", paper_motion_window_s=w)
        t = np.array([e.t_s for e in ests])
        mot = np.array([e.motion for e in ests])
        vertical = np.asarray(truth.motion_at(t)) == "vertical"
        err = position_errors_m(t, np.array([e.position_m for e in ests]), truth)
        out[w] = (np.mean(mot[vertical] == "vertical"), err[t >= 7.0].mean())   # (the hover at the top)
    # measured, 1.6 s / 0.8 s: vertical share 0.60 / 0.28, error at the top 0.43 / 0.57 m
    # (seed 3); seeds 4, 5: 0.60 / 0.12, 0.38 / 0.69 m and 0.52 / 0.32, 0.36 / 0.67 m
    assert out[1.6][0] > 0.45 and out[1.6][0] > 1.5 * out[0.8][0], out
    assert out[1.6][1] < 0.55 and out[1.6][1] < 0.85 * out[0.8][1], out


def test_the_elevation_bias_table_fits_the_front_end(tmp_path):
    """``el_bias_table_deg`` against truth on a render through the current front end: a hover
    6 m north of the array (13.6 deg), a leg out to 10 m, a hover there (8.3 deg). The
    table fitted to an earlier front end left the near hover
    1.0-1.3 deg low (its range 0.5 m long); this one 0.1-0.3 deg high, and the far hover
    0.9 deg high (0.5-0.7 before). Seeds 3-5, the bounds with margin."""
    import math

    from aim_mav.config import Node
    from aim_mav.sim.scenario import scenario_from_node

    scn = scenario_from_node(Node({
        "name": "el_bias", "site": "paper_lab_los", "drone": "dji_mini2", "start_m": [9.0, 6.8, 1.5],
        "plan": [{"hover": {"duration_s": 6.0}}, {"horizontal": {"dy_m": 4.0, "speed_m_s": 1.0}},
                 {"hover": {"duration_s": 6.0}}],
        "noise": {"ambient_db": 35.0, "mic_self_noise_db": 35.0},
    }, source="el_bias"), relative_to=None)
    rec, drone, windows, truth = _observed(scn, 3, tmp_path)
    arr = rec.manifest.arrays[0].placement
    c = rec.manifest.speed_of_sound_m_s
    trk = Tracker([arr], drone, speed_of_sound_m_s=c)
    centre = np.asarray(arr.position_m)
    t_s, err = [], []
    for t, obs in windows:
        u = trk._doa_unit(obs[0])
        if u is None:
            continue
        p = truth.position_at(np.array([t]))[0]
        d = truth.position_at(np.array([t - np.linalg.norm(p - centre) / c]))[0] - centre
        t_s.append(t)
        err.append(math.degrees(math.asin(u[2])) - math.degrees(math.atan2(d[2], math.hypot(d[0], d[1]))))
    t_s, err = np.array(t_s), np.array(err)
    near, far = (t_s > 1.0) & (t_s < 6.0), t_s > t_s[-1] - 5.0
    assert near.sum() > 60 and far.sum() > 60
    assert abs(np.median(err[near])) < 0.5, np.median(err[near])
    assert abs(np.median(err[far])) < 1.2, np.median(err[far])
