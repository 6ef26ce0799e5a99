"""Route aid: progress along a route whose legs turn back on themselves.

An out-and-back leg (the warehouse flight goes into region C and back the same way) ends at
a waypoint where the bearings fit the outbound leg's end and the return leg's start equally
well, and keep fitting the outbound leg all the way back: only reaching the waypoint can
advance the route. Without that the track stayed on the outbound leg and the route held it
there when the drone turned onto the next one (warehouse tuning render: 5.8 m mean error).

Figures when the tolerances were set (seed below): mean 3-D error on the last leg 0.07 m;
1.02 m when the segment is not advanced at the turning point.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aim_mav.records import Observation
from aim_mav.tracking import Aids, Tracker, TrackerConfig
from tests.tracking.synth import Seg, build_truth, placement, synthesize, track_errors

SEED = 20261219
START = (2.0, 2.0, 0.3)
ROUTE = (START, (2.0, 2.0, 1.5), (10.0, 2.0, 1.5), (2.0, 2.0, 1.5), (2.0, 9.0, 1.5))


def test_an_out_and_back_leg_advances_the_route_at_its_turning_point():
    segs = [Seg("hover", 1.0), Seg("vertical", 3.0, dz_m=1.2, ramp_s=1.0), Seg("hover", 2.0),
            Seg("horizontal", 9.0, move_m=(8.0, 0.0), ramp_s=1.2), Seg("hover", 2.0),
            Seg("horizontal", 9.0, move_m=(-8.0, 0.0), ramp_s=1.2), Seg("hover", 2.0),
            Seg("horizontal", 8.0, move_m=(0.0, 7.0), ramp_s=1.2), Seg("hover", 2.0)]
    truth = build_truth(START, segs)
    # far along the legs' line: its bearings barely tell one end of the leg from the other
    run = synthesize(truth, [placement("a1", (-14.0, 3.0, 0.05))], np.random.default_rng(SEED))
    trk, last_leg = track_errors(run, Aids(takeoff_m=START, route_m=ROUTE), after_s=28.0)
    assert len(last_leg) > 150
    assert np.mean(last_leg) < 0.5
    assert trk._route_seg == len(ROUTE) - 2


MIRROR_ROUTE = (START, (2.0, 2.0, 1.5), (10.0, 2.0, 1.5), (10.0, 9.0, 1.5))
# the take-off pad of the later tests, and the climb from it to 1.5 m
PAD = (7.0, 1.0, 0.3)
CLIMB = [Seg("hover", 1.0), Seg("vertical", 3.0, dz_m=1.2, ramp_s=1.0), Seg("hover", 1.5)]


def _route_tracker(run, route, **config) -> Tracker:
    """The default tracker on ``run`` with the take-off aid at the route's first point."""
    return Tracker(run.arrays, run.drone, speed_of_sound_m_s=run.c_m_s, aids=Aids(takeoff_m=route[0], route_m=route),
                   config=TrackerConfig(el_bias_table_deg=(), **config))


def _error_m(e, truth) -> float:
    return float(np.linalg.norm(np.array(e.position_m) - truth.at(e.t_s)))


def _midway_on_the_first_level_leg(**config) -> Tracker:
    """Tracked to 9 s, mid-way along the route's first level leg (segment 1)."""
    segs = [Seg("hover", 1.0), Seg("vertical", 3.0, dz_m=1.2, ramp_s=1.0), Seg("hover", 2.0),
            Seg("horizontal", 9.0, move_m=(8.0, 0.0), ramp_s=1.2), Seg("hover", 2.0)]
    run = synthesize(build_truth(START, segs), [placement("a1", (6.0, -4.0, 0.05))], np.random.default_rng(SEED))
    trk = _route_tracker(run, MIRROR_ROUTE, **config)
    for obs in run.windows:
        if obs[0].t_s > 9.0:
            break
        trk.update(obs[0].t_s, obs)
    assert trk._route_seg == 1
    return trk


def test_the_mirrored_hypothesis_does_not_move_the_route():
    """The route's progress is one state for both radial-sign hypotheses. Dead-reckoned past
    a corner while deaf, the mirrored one used to advance it, and the route then pulled the
    reported track onto the next leg (NLoS square, tuning seed 0 with the reporting shift:
    1.8 m jump, 5.7 m off a few seconds later; mean 1.30 -> 0.89 m with this)."""
    trk = _midway_on_the_first_level_leg()
    f = trk._filter.copy()
    f.ekf.x[:3, 0] = np.array(MIRROR_ROUTE[2]) + (0.3, 0.0, 0.0)   # past its end
    trk._apply_aids(trk._filter.t_s, f, (), count=False)
    assert trk._route_seg == 1
    trk._apply_aids(trk._filter.t_s, f, (), count=True)
    assert trk._route_seg == 2


def test_the_mirrored_hypothesis_snaps_itself_not_the_route_to_a_weak_azimuth():
    """The weak-azimuth snap onto the next segment: the mirror's moves only the mirror."""
    trk = _midway_on_the_first_level_leg(weak_update_every=1, weak_relock_n=1)
    st = trk.arrays["a1"]
    target = np.array([10.0, 4.0, 1.5])                     # on segment 2
    d = st.pose.rotation.T @ (target - st.pose.centre_m)
    dead_reckoned = np.array([10.0, 8.0, 1.5])              # further on: the azimuth update rejects it
    trk._weak_azimuth = lambda st, t_h: (float(np.arctan2(d[1], d[0])), np.radians(0.5))
    for count, seg_after in ((False, 1), (True, 2)):
        f = trk._filter.copy()
        f.ekf.x[:3, 0] = dead_reckoned
        st.weak_k = 1      # due (the mirror's call counts no window: the main filter's did)
        trk._weak_update(f, st, trk._filter.t_s, 0.0, count)
        assert np.linalg.norm(f.position[:2] - target[:2]) < 0.3, count   # snapped onto segment 2
        assert trk._route_seg == seg_after, count


def _on_the_last_leg_flying_at(trk: Tracker, speed_m_s: float, along_m: float = 1.5):
    """A copy of the filter on segment 2, ``along_m`` north of MIRROR_ROUTE[2], flying north
    at ``speed_m_s``; segment 2 just entered, with a learnt pause of 3 s at the waypoints."""
    trk._dwell_s, trk._leg_speed = 3.0, 1.0
    trk._enter_segment(2)
    f = trk._filter.copy()
    f.ekf.x[:3, 0] = np.array(MIRROR_ROUTE[2]) + (0.0, along_m, 0.0)
    f.ekf.x[3:6, 0] = (0.0, speed_m_s, 0.0)
    return f


def test_a_segment_recognised_once_the_drone_flies_it_is_no_pause_when_the_arrays_go_deaf():
    """Deaf just after the route advanced, the drone is held at the waypoint for the pause
    learnt at the others, unless it was heard flying the new segment already: the bearings
    often recognise a segment only once the drone is on it (warehouse tuning render, seed 0:
    at 2 m/s into region C the track stood still for 2 s, 4 m behind)."""
    trk = _midway_on_the_first_level_leg()
    st = trk.arrays["a1"]
    ob = Observation(trk._filter.t_s, "a1", None, None)

    def heard(f):   # one LoS bearing toward the filter's own position
        d = st.pose.rotation.T @ (f.position - st.pose.centre_m)
        return [(st, ob, d / np.linalg.norm(d), None, False)]

    for heard_first, speed_after in ((False, 0.0), (True, 1.0)):
        f = _on_the_last_leg_flying_at(trk, 1.0)
        if heard_first:
            trk._apply_aids(f.t_s, f, heard(f), count=True)
        for _ in range(5):                    # five deaf windows
            trk._apply_aids(f.t_s, f, [], count=True)
        assert abs(f.velocity[1] - speed_after) < 0.15, heard_first

    # arriving at the corner, the velocity points along the previous segment: still a pause
    f = _on_the_last_leg_flying_at(trk, 0.0)
    f.ekf.x[3:6, 0] = (1.0, 0.0, 0.0)
    trk._apply_aids(f.t_s, f, heard(f), count=True)
    assert not trk._seg_left

    # a bearing that flings the velocity to 5 m/s for a window (legs flown at 1 m/s) is no
    # drone leaving the waypoint (warehouse render, seed 21: a jump onto the next leg, then
    # 3 s dead-reckoned along it at cruise speed while the drone paused at the corner, 2.6 m)
    f = _on_the_last_leg_flying_at(trk, 5.0)
    trk._apply_aids(f.t_s, f, heard(f), count=True)
    assert not trk._seg_left

    # nor is a track drifting along the next leg before it has gone a metre: biased
    # elevations of an array whose ray runs along that leg pull it there while the drone
    # pauses (warehouse tuning render at the reporting shift, seed 9: dead-reckoned at cruise
    # speed from 0.6 s after the corner, 2.9 m ahead 1.5 s later; region B 0.60 -> 0.49 m)
    for along_m, left in ((0.5, False), (1.5, True)):
        f = _on_the_last_leg_flying_at(trk, 1.0, along_m)
        trk._apply_aids(f.t_s, f, heard(f), count=True)
        assert trk._seg_left is left, along_m


def test_a_weak_azimuth_far_ahead_on_the_next_segment_does_not_snap_the_track():
    """Deaf on a route, weak azimuths that keep missing the track snap it to where their ray
    meets the route. On the next segment, further along than ``weak_relock_ahead_m``, the
    ray is a path round an obstacle's corner (warehouse tuning render, seed 3: a snap 6.6 m
    ahead onto the next leg while the drone was still coming up the aisle; region B 0.91 ->
    0.67 m without it). Along the current segment a track may lag that far (held at the
    waypoint, or stuck), and behind it the drone paused: those still snap."""
    trk = _midway_on_the_first_level_leg(weak_update_every=1, weak_relock_n=1)
    st = trk.arrays["a1"]
    midway = trk._filter.position.copy()

    def snapped(target, at=midway, next_segment=False) -> np.ndarray:
        target = np.asarray(target, float)
        d = st.pose.rotation.T @ (target - st.pose.centre_m)
        trk._weak_azimuth = lambda st, t_h: (float(np.arctan2(d[1], d[0])), np.radians(0.5))
        if next_segment:   # (from this array every ray to segment 2 crosses segment 1 first)
            trk._route_ray_point = lambda pose, az, sigma, f_pos: (2, target, 0.3)
        f = trk._filter.copy()
        f.ekf.x[:3, 0] = at
        st.weak_k = 1
        trk._weak_update(f, st, trk._filter.t_s, 0.0, False)
        del trk._weak_azimuth
        if next_segment:
            del trk._route_ray_point
        return f.position[:2]

    far = (10.0, 5.0, 1.5)                       # on segment 2, 8.6 m along the route
    assert np.linalg.norm(snapped(far, next_segment=True) - midway[:2]) < 0.3
    near = (10.0, 3.0, 1.5)                      # on segment 2, 2.5 m along from (8.5, 2)
    assert np.linalg.norm(snapped(near, at=np.array([8.5, 2.0, 1.5]), next_segment=True) - near[:2]) < 0.3
    for target in ((midway[0] + 5.0, 2.0, 1.5), (midway[0] - 1.5, 2.0, 1.5)):   # on segment 1
        assert np.linalg.norm(snapped(target) - target[:2]) < 0.3, target


def test_deaf_on_a_route_the_along_route_sigma_grows_with_the_time_deaf():
    """Deaf on a route, the progress is dead-reckoned at the legs' speed, pinned every
    window by a pseudo-measurement of sigma ``route_speed_sigma_m_s``. Its error is that
    speed's error held all along, so the along-route sigma grows as that sigma times the
    time deaf. Without this it stayed at 0.1-0.6 m while the track ran up to 10 m ahead in
    the 3-array warehouse's dead zone (tuning seed 0, region C: 4.06 -> 2.34 m with it,
    its share of errors inside the reported 95 % ellipsoid 0.67 -> 0.71). Across the route
    the route itself keeps the sigma small."""
    trk = _midway_on_the_first_level_leg()
    trk._leg_speed = 1.0
    f = trk._filter.copy()
    sd0 = np.sqrt(np.diag(f.P)[:2])
    deaf_s, dt = 4.0, 0.05
    for _ in range(round(deaf_s / dt)):
        trk._t_last += dt
        trk._dt = dt
        trk._apply_aids(f.t_s, f, [], count=True)
    sd = np.sqrt(np.diag(f.P)[:2])
    grown = trk.cfg.route_speed_sigma_m_s * deaf_s            # 1.2 m along segment 1 (+x)
    assert 0.9 * grown < sd[0] < np.hypot(grown, sd0[0]) + 0.05, (sd0, sd)
    assert sd[1] < 0.35, sd


def test_deaf_on_a_route_the_track_flies_at_the_legs_cruise_speed_and_brakes_into_corners():
    """Deaf on a route, the progress is dead-reckoned at the legs' cruise speed, learnt over
    the middle half of the legs heard, and braking into a waypoint where the route turns.
    The median over whole legs counts the ramps: on the warehouse renders (2 m/s legs, 4 s
    ramps) it read 1.7 m/s, and the track lagged ~1 m along the deaf aisle of region B.
    Region B, nine warehouse renders: mean 0.479 -> 0.432 m; every 3- and 4-array
    warehouse render improved. (One array's acoustic speed pseudo-measurement is off here:
    on this synthetic leg it reads 0.2 m/s and holds the filter's speed down.)

    Figures when the tolerances were set (seed below): cruise 1.58 m/s (truth 1.60),
    whole-leg median 1.35 m/s; seeds 1 and 2: 1.52 / 1.53 and 1.34 / 1.14 m/s."""
    cruise = 8.0 / (9.0 - 4.0)                       # the synthetic leg's trapezoid, 4 s ramps
    truth = build_truth(START, CLIMB + [Seg("horizontal", 9.0, move_m=(8.0, 0.0), ramp_s=4.0), Seg("hover", 2.0)])
    run = synthesize(truth, [placement("a1", (6.0, -4.0, 0.05))], np.random.default_rng(SEED))
    trk = _route_tracker(run, MIRROR_ROUTE, speed_max_site_arrays=0)
    for obs in run.windows:
        trk.update(obs[0].t_s, obs)
    assert abs(trk._cruise_speed - cruise) < 0.1 * cruise, trk._cruise_speed
    assert trk._leg_speed < 0.9 * cruise, trk._leg_speed
    trk._route_seg = 1                               # (2, 2) -> (10, 2), a right-angle turn at its end
    assert trk._route_dr_speed(np.array([6.0, 2.0, 1.5])) == trk._cruise_speed
    braking = np.sqrt(2 * trk.cfg.route_brake_m_s2 * 0.2)           # 0.2 m to go
    assert abs(trk._route_dr_speed(np.array([9.8, 2.0, 1.5])) - braking) < 1e-9
    assert trk._route_dr_speed(np.array([10.2, 2.0, 1.5])) == 0.3   # at or past it: still moving
    # a waypoint the route runs straight through is no reason to brake; its last one is
    straight = _route_tracker(run, (START, (2.0, 2.0, 1.5), (6.0, 2.0, 1.5), (10.0, 2.1, 1.5)))
    assert straight._route_brakes == [True, False, True]


def test_a_vertical_reading_on_a_level_route_leg_does_not_stop_the_track():
    """A leg flown straight away from the array moves its elevation alone, the signature of a
    climb, and the thrust may read one too (warehouse renders: a 2 m/s leg along one array's
    line of sight, read "vertical" for a second, stopped 2.5 m behind the drone). On a level
    leg of the route that reading is no reason for v_xy = 0. The reading is forced here for
    3 s in the middle of the leg; with v_xy = 0 the track fell ~2 m behind (max ~3.8 m)."""
    truth = build_truth(PAD, CLIMB + [Seg("horizontal", 8.0, move_m=(0.0, 10.0), ramp_s=1.2),
                                      Seg("hover", 2.0)])
    run = synthesize(truth, [placement("a1", (7.0, -1.0, 0.05))], np.random.default_rng(SEED))
    route = (PAD, (7.0, 1.0, 1.5), (7.0, 11.0, 1.5))
    trk = _route_tracker(run, route)
    forced = (8.0, 11.0)
    now = {"t": 0.0}
    classify, el_moving = trk.classifier.update, trk._elevation_moving
    trk.classifier.update = lambda *a, **k: "vertical" if forced[0] < now["t"] < forced[1] else classify(*a, **k)
    trk._elevation_moving = lambda per: True if forced[0] < now["t"] < forced[1] else el_moving(per)
    err, motion = [], []
    for obs in run.windows:
        now["t"] = obs[0].t_s
        e = trk.update(obs[0].t_s, obs)
        if e is not None and forced[0] < e.t_s < forced[1] + 0.5:
            err.append(_error_m(e, truth))
            motion.append(e.motion)
    assert np.mean([m == "vertical" for m in motion]) > 0.8
    assert np.mean(err) < 0.6           # measured 0.2-0.4 m over seeds 0-2
    assert max(err) < 1.2


def test_a_wall_image_does_not_inflate_the_filter_without_bound():
    """A sharp, LoS-looking DoA 50 deg off for 4 s (a wall's image): every bearing is gated
    out, and every 5 rejections widened P 4x, until the sigma along the route reached the
    30 m cap while the route held the cross-route one; when the direct path came back the
    track locked 20 m off. A filter already that unsure is not overconfident: no further
    widening past ``inflate_max_sigma_m`` (measured: 13 m and 4.2 m; 31 m and 19.8 m before)."""
    truth = build_truth(PAD, CLIMB + [Seg("horizontal", 10.0, move_m=(8.0, 8.0), ramp_s=1.2),
                                      Seg("hover", 2.0)])
    run = synthesize(truth, [placement("a1", (7.0, -1.0, 0.05))], np.random.default_rng(0))
    route = (PAD, (7.0, 1.0, 1.5), (15.0, 9.0, 1.5))
    trk = _route_tracker(run, route)
    sigma, err = [], []
    for obs in run.windows:
        t = obs[0].t_s
        if 8.0 < t < 12.0:
            obs = [dataclasses.replace(o, doa=dataclasses.replace(o.doa, azimuth_rad=o.doa.azimuth_rad + np.radians(50.0)))
                   for o in obs]
        e = trk.update(t, obs)
        if e is not None and 8.0 < e.t_s < 13.0:
            sigma.append(max(e.sigma_m))
            err.append(_error_m(e, truth))
    assert max(sigma) < 20.0
    assert max(err) < 6.0


def test_a_bearing_beside_a_corner_does_not_pull_the_track_off_the_route():
    """At a corner the route's constraint was only across the segment: a DoA pointing at an
    edge beside the corner (here 1.5 m before it, on the next leg's line) pulled the track
    along that line, backwards, while the drone paused (warehouse renders: up to 2 m). Past
    either end of its segment the track is now pulled to that end, along the segment too:
    error 0.50 m during the pause (1.2 m before)."""
    truth = build_truth(PAD, CLIMB + [Seg("horizontal", 6.0, move_m=(6.0, 0.0), ramp_s=1.2), Seg("hover", 3.0),
                                      Seg("horizontal", 6.0, move_m=(0.0, 7.0), ramp_s=1.2), Seg("hover", 2.0)])
    arr = placement("a1", (9.6, -8.4, 0.05))      # its ray to the corner runs 20 deg off the next leg
    run = synthesize(truth, [arr], np.random.default_rng(SEED))
    route = (PAD, (7.0, 1.0, 1.5), (13.0, 1.0, 1.5), (13.0, 8.0, 1.5))
    trk = _route_tracker(run, route)
    d = np.array([13.0, -0.5, 1.5]) - np.array(arr.position_m)
    az, el = float(np.arctan2(d[1], d[0])), float(np.arctan2(d[2], np.hypot(d[0], d[1])))
    err = []
    for obs in run.windows:
        t = obs[0].t_s
        if 12.0 < t < 15.0:       # the pause at the corner (12-15 s)
            obs = [dataclasses.replace(o, doa=dataclasses.replace(o.doa, azimuth_rad=az, elevation_rad=el)) for o in obs]
        e = trk.update(t, obs)
        if e is not None and 12.5 < e.t_s < 15.0:
            err.append(_error_m(e, truth))
    assert np.mean(err) < 0.75
    assert max(err) < 0.9


def _unit(st, p) -> np.ndarray:
    """The array-frame direction from array state ``st`` to the site point ``p``."""
    d = st.pose.rotation.T @ (np.asarray(p, dtype=float) - st.pose.centre_m)
    return d / np.linalg.norm(d)


def _route_miss_deg(trk: Tracker, st, u: np.ndarray, k: int) -> float:
    """The route vote's miss of direction ``u`` from segment ``k`` (LoS weights), in degrees."""
    az, el = float(np.arctan2(u[1], u[0])), float(np.arcsin(u[2]))
    return float(np.degrees(np.sqrt(trk._route_miss2(k, st.pose, az, el, trk.cfg.route_el_deweight, None))))


@pytest.mark.parametrize("cap_rad, segment_after", [(TrackerConfig().route_vote_cap_rad, 1), (0.0, 2)])
def test_one_arrays_reflection_does_not_outvote_anothers_direct_bearing(cap_rad, segment_after):
    """Near a corner the route's next segment is voted for by every array's bearing. Coming out
    of the warehouse's aisle, one array heard the drone directly (0.5 deg from this leg, 5 deg
    from the next; here 0 and 3) while another heard a rack's reflection (5 deg from the next
    leg, 10 from this one): the squared misses summed, the reflection decided, and the track turned the
    corner 3 m early (region B, tuning renders at the reporting shift: up to 3 m; mean over
    nine 0.58 -> 0.46 m with the cap). Each array's miss now counts at most
    ``route_vote_cap_rad``; without the cap (0) the route advances here."""
    segs = [Seg("hover", 1.0), Seg("vertical", 3.0, dz_m=1.2, ramp_s=1.0), Seg("hover", 2.0),
            Seg("horizontal", 9.0, move_m=(8.0, 0.0), ramp_s=1.2), Seg("hover", 2.0)]
    run = synthesize(build_truth(START, segs), [placement("a1", (6.0, -4.0, 0.05)), placement("a2", (-4.0, 12.0, 0.05))],
                     np.random.default_rng(SEED))
    trk = _route_tracker(run, MIRROR_ROUTE, route_vote_cap_rad=cap_rad)
    for obs in run.windows:
        if obs[0].t_s > 9.0:
            break
        trk.update(obs[0].t_s, obs)
    assert trk._route_seg == 1
    drone = np.array([7.6, 2.0, 1.5])          # on segment 1, 2.4 m before its end
    a1, a2 = trk.arrays["a1"], trk.arrays["a2"]
    direct = _unit(a1, drone)
    el, az = np.radians(20.0), np.radians(-27.0)
    reflection = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    # the premise: a1 fits this leg exactly, a2 the next one better than this one, by more
    m1 = [_route_miss_deg(trk, a1, direct, k) for k in (1, 2)]
    m2 = [_route_miss_deg(trk, a2, reflection, k) for k in (1, 2)]
    assert m1[0] < 0.1 and 2.5 < m1[1] < 4.0, m1
    assert 9.0 < m2[0] < 11.0 and 4.0 < m2[1] < 6.0, m2
    for _ in range(2 * trk.cfg.route_hold_windows):
        trk._route_segment_from_bearings([(a1, None, direct, None, False), (a2, None, reflection, None, False)], drone)
    assert trk._route_seg == segment_after


def test_behind_a_shelf_before_any_leg_was_heard_the_track_does_not_run_off():
    """Behind a shelf from the start (erratic NLoS DoAs only): after the take-off the route
    has no leg speed to dead-reckon at yet, and nothing held v_xy, so the wandering NLoS
    azimuths ran the hovering track off at up to 2.3 m/s. Until a leg speed is known the
    weak v_xy = 0 of a flight without a route applies (measured: at most 1.3 m/s)."""
    truth = build_truth((4.0, 4.0, 0.0), [Seg("hover", 2.0), Seg("vertical", 3.5, dz_m=1.5, ramp_s=1.0),
                                          Seg("hover", 8.0)])
    run = synthesize(truth, [placement("a1", (9.0, 0.8, 0.05))], np.random.default_rng(1), nlos={"a1": [(0.0, 100.0)]})
    route = ((4.0, 4.0, 0.0), (4.0, 4.0, 1.5), (14.0, 4.0, 1.5))
    trk = _route_tracker(run, route)
    speed = []
    for obs in run.windows:
        e = trk.update(obs[0].t_s, obs)
        if e.t_s > 6.0:
            speed.append(float(np.hypot(*e.velocity_m_s[:2])))
    assert max(speed) < 2.0
