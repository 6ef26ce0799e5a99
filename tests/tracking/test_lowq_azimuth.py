"""Low-quality azimuths of a LoS array: where reflections displace some pairs' GCC peaks the
DoA quality falls below the floor, yet the azimuth stays as accurate as above it (tuning
renders, LoS windows below the floor: median azimuth error 0.43 deg, elevation 3.6 deg).
A run of such azimuths that continue each other, soon after the array's last accepted
bearing, is used azimuth-only; behind an obstacle the same quality comes with scattered
azimuths, which are not.

Figures when the tolerances were set (seed below): 10 m square, one array, the take-off
point known; from 21 to 25 s of the second leg every DoA at quality 0.02 with the true
azimuth (0.5 deg noise) and the elevation off by up to 6 deg: mean 3-D error over 21-27 s
1.67 m with, 2.18 m without (the track coasts, its velocity damped, and falls behind;
azimuth alone leaves the range to drift, and as it drifts the level test turns some windows
away). Seeds +1, +2: 1.44 / 2.64, 1.27 / 2.39 m. The same
stretch with uniformly random azimuths, or 8 dB quieter (a shadow: at a rack's end the
diffracted path keeps a steady azimuth, several degrees off, 4-11 dB down): identical tracks.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from aim_mav.records import DoaEstimate
from aim_mav.tracking import Aids
from tests.tracking.synth import emission_point, one_array_run, square_flight, track_errors

SEED = 20261219
LOWQ_S = (21.0, 25.0)
TAKEOFF = (2.0, 2.0, 0.3)


def _lowq_run(random_azimuth: bool, level_drop_db: float = 0.0):
    run, rng = one_array_run(square_flight(10.0, start=TAKEOFF, leg_s=9.0, descend=False), SEED)
    arr = run.arrays[0]
    for w, obs in enumerate(run.windows):
        ob = obs[0]
        if ob.doa is None or not LOWQ_S[0] <= ob.t_s < LOWQ_S[1]:
            continue
        d = arr.rotation.T @ (emission_point(run, w) - np.asarray(arr.position_m, float))
        az = float(np.arctan2(d[1], d[0])) + rng.normal(0.0, np.radians(0.5))
        if random_azimuth:
            az = rng.uniform(-np.pi, np.pi)
        el = float(np.arctan2(d[2], np.hypot(d[0], d[1]))) + rng.uniform(-np.radians(6.0), np.radians(6.0))
        obs[0] = dataclasses.replace(ob, doa=DoaEstimate(azimuth_rad=az, elevation_rad=max(el, 0.0), quality=0.02,
                                                         sharpness=0.1, residual_s=1e-5),
                                     level_db=ob.level_db - level_drop_db)
    return run


def _errors(run, **cfg):
    _, err = track_errors(run, Aids(takeoff_m=TAKEOFF), after_s=0.0, **cfg)
    t = np.array([w[0].t_s for w in run.windows])[-len(err):]
    return err[(t >= LOWQ_S[0]) & (t < LOWQ_S[1] + 2.0)]


def test_low_quality_azimuths_of_a_los_array_keep_the_track():
    run = _lowq_run(random_azimuth=False)
    err = _errors(run)
    err_off = _errors(run, lowq_az=False)
    assert len(err) == len(err_off) > 100
    assert err.mean() < 1.9
    assert err.mean() < 0.85 * err_off.mean()


def test_scattered_low_quality_azimuths_are_not_used():
    run = _lowq_run(random_azimuth=True)
    assert np.allclose(_errors(run), _errors(run, lowq_az=False))


def test_low_quality_azimuths_in_an_obstacles_shadow_are_not_used():
    run = _lowq_run(random_azimuth=False, level_drop_db=8.0)
    assert np.allclose(_errors(run), _errors(run, lowq_az=False))
