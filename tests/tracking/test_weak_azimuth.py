"""Weak azimuths: deep behind an obstacle every DoA falls below the quality floor, yet the
median azimuth over a second still points at the drone (the path over the obstacle's top
keeps the azimuth). On a route the tracker otherwise dead-reckons along the legs at the leg
speed and runs ahead of a drone that pauses at the corners; the weak azimuths pull it back,
and where they keep disagreeing with the dead-reckoned point, snap it onto the route.

Figures when the tolerances were set (seed below): 10 m square flown with 2 s pauses at the
corners, route and take-off aids, LoS until 14 s then every DoA at quality 0 with 6 deg
azimuth noise and 20 % uniform outliers: mean 3-D error after 14 s 0.43 m with weak
azimuths, 6.2 m without (dead reckoning runs ahead at each pause, 10 m by the end). Uniformly
random weak DoAs instead: 6.2 m both ways (never used: their interquartile range is far above
30 deg). Before the along-route sigma grew with the time deaf it was 0.67 m: the dead-reckoned
point looked certain, the azimuths were gated out and had to snap the track back instead.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from aim_mav.records import DoaEstimate
from aim_mav.tracking import Aids
from tests.tracking.synth import emission_point, one_array_run, square_flight, track_errors

SEED = 20261218
DEAF_FROM_S = 14.0
ROUTE = ((2.0, 2.0, 0.3), (2.0, 2.0, 1.5), (12.0, 2.0, 1.5), (12.0, 12.0, 1.5), (2.0, 12.0, 1.5), (2.0, 2.0, 1.5))


def _weak_run(random_azimuth: bool):
    """LoS until DEAF_FROM_S, then every DoA has quality 0: the true azimuth with 6 deg noise
    and 20 % outliers (or, ``random_azimuth``, uniformly random), the elevation meaningless."""
    run, rng = one_array_run(square_flight(10.0, start=(2.0, 2.0, 0.3), leg_s=11.0, yaw_at_corners=False,
                                           hover_s=2.0, descend=False), SEED)
    arr = run.arrays[0]
    for w, obs in enumerate(run.windows):
        ob = obs[0]
        if ob.doa is None or ob.t_s < DEAF_FROM_S:
            continue
        d = arr.rotation.T @ (emission_point(run, w) - np.asarray(arr.position_m, float))
        az = float(np.arctan2(d[1], d[0])) + rng.normal(0.0, np.radians(6.0))
        if random_azimuth or rng.random() < 0.2:
            az = rng.uniform(-np.pi, np.pi)
        obs[0] = dataclasses.replace(ob, doa=DoaEstimate(azimuth_rad=az, elevation_rad=rng.uniform(0.0, 1.2),
                                                         quality=0.0, sharpness=1.0, residual_s=1e-4),
                                     level_db=ob.level_db - 15.0)
    return run, Aids(takeoff_m=ROUTE[0], route_m=ROUTE)


def _track(run, aids, **cfg):
    return track_errors(run, aids, after_s=DEAF_FROM_S, **cfg)


def test_weak_azimuths_hold_a_route_through_pauses_the_dead_reckoning_misses():
    run, aids = _weak_run(random_azimuth=False)
    _, err = _track(run, aids)
    _, err_off = _track(run, aids, weak_az=False)
    assert len(err) == len(err_off) > 850          # an estimate every window, deaf or not
    assert err.mean() < 0.6
    assert err.mean() < 0.3 * err_off.mean()


def test_scattered_weak_azimuths_are_not_used():
    run, aids = _weak_run(random_azimuth=True)
    _, err = _track(run, aids)
    _, err_off = _track(run, aids, weak_az=False)
    assert np.allclose(err, err_off)
