"""The tracker end to end on synthetic observations: accuracy, classification, NLoS, time stamps.

Figures (seeded synthetic suite, see synth.py), measured when these tolerances were set:
one 6-mic array, 10 m square, take-off aid: mean 3-D error ~0.39 m (aim; paper mode ~2.0 m;
aim without any aid ~0.9 m);
four corner arrays with NLoS intervals, no aid: ~0.06 m (aim).
"""

from __future__ import annotations

import dataclasses
import math
import types

import numpy as np
import pytest

from aim_mav.config import load_drone
from aim_mav.eval.metrics import ellipsoid_coverage
from aim_mav.records import BpfEstimate, DoaEstimate, Observation
from aim_mav.tracking import Aids, Tracker, TrackerConfig, TrackingError
from tests.tracking.synth import Seg, SynthRun, build_truth, one_array_run, placement, square_flight, synthesize


# the synthetic observations have no ceiling reflection: no elevation-bias correction
SYNTH_CFG = TrackerConfig(el_bias_table_deg=())


def run_tracker(run: SynthRun, *, mode: str = "aim", aids: Aids | None = None):
    trk = Tracker(run.arrays, run.drone, speed_of_sound_m_s=run.c_m_s, mode=mode, aids=aids or Aids(), config=SYNTH_CFG)
    out = []
    for w, obs in enumerate(run.windows):
        e = trk.update(obs[0].t_s, obs)
        out.append((w, e, trk))
    return trk, [(w, e) for w, e, _ in out]


def errors(run: SynthRun, ests) -> np.ndarray:
    return np.array([np.linalg.norm(np.array(e.position_m) - run.truth.at(e.t_s)) for _, e in ests if e is not None])


def takeoff(run: SynthRun) -> Aids:
    return Aids(takeoff_m=tuple(float(x) for x in run.truth.pos_m[0]))


def test_one_array_square_accuracy_and_motion(square_one_array):
    run = square_one_array
    trk, ests = run_tracker(run, aids=takeoff(run))
    err = errors(run, ests)
    assert len(err) == len(run.windows)          # one estimate per update from the first fix on
    assert err.mean() < 0.7                      # measured ~0.39 m (the paper, on real data: 1.43 m)
    ok = [e.motion == run.truth.motion_at(e.t_s) for w, e in ests if e is not None and run.los[w].all()]
    assert np.mean(ok) >= 0.90


def test_four_array_fusion_accuracy_and_nlos_detection(square_four_arrays):
    run = square_four_arrays
    trk = Tracker(run.arrays, run.drone, speed_of_sound_m_s=run.c_m_s, config=SYNTH_CFG)
    tp = fp = fn = 0
    errs = []
    for w, obs in enumerate(run.windows):
        e = trk.update(obs[0].t_s, obs)
        for k, a in enumerate(run.arrays):
            det, truth = trk.arrays[a.id].nlos.nlos, not run.los[w, k]
            tp += det and truth
            fp += det and not truth
            fn += truth and not det
        if e is not None:
            errs.append(np.linalg.norm(np.array(e.position_m) - run.truth.at(e.t_s)))
    assert trk.summary().fix_source == "triangulation"
    assert np.mean(errs) < 0.3                   # measured ~0.06 m
    assert tp / (tp + fp) >= 0.8 and tp / (tp + fn) >= 0.8


def test_emission_time_stamps(square_four_arrays):
    run = square_four_arrays
    trk = Tracker(run.arrays, run.drone, speed_of_sound_m_s=run.c_m_s, config=SYNTH_CFG)
    centres = np.array([a.position_m for a in run.arrays])
    n = 0
    t_prev = -np.inf
    for w, obs in enumerate(run.windows):
        e = trk.update(obs[0].t_s, obs)
        if e is not None:
            assert e.t_s > t_prev            # strictly increasing emission stamps, no gaps
            t_prev = e.t_s
        if e is None or w < 40:
            continue
        r = np.linalg.norm(centres - np.array(e.position_m), axis=1).min()
        assert abs(e.t_s - (obs[0].t_s - r / run.c_m_s)) < 1e-3          # own range
        r_true = np.linalg.norm(centres - run.truth.at(e.t_s), axis=1).min()
        # true range: 1.5 ms is 0.5 m of range; the worst window (33.06 s, a3 just out of
        # NLoS) measured 0.99 ms, then 1.004 ms once the hold released at 0.8 dB
        assert abs(e.t_s - (obs[0].t_s - r_true / run.c_m_s)) < 1.5e-3
        n += 1
    assert n > 500


def test_coasting_through_3s_nlos(square_nlos_gap):
    run = square_nlos_gap
    trk, ests = run_tracker(run, aids=takeoff(run))
    gap = [(w, e) for w, e in ests if e is not None and 19.3 <= e.t_s <= 22.0]
    assert len(gap) >= 50                        # every update in the gap produced an estimate
    sig = np.array([max(e.sigma_m) for _, e in gap])
    # the coast adds variance (measured 0.21 m^2 on the worst axis, the reported covariance's
    # steady DoA-bias terms on top of it unchanged)
    assert sig[-1] ** 2 - sig[0] ** 2 > 0.1
    assert all(e.status in ("coasting", "lost") for _, e in gap[20:])
    assert not any(e.los for _, e in gap[20:])


def test_a_climb_behind_a_shelf_is_flown_on_the_acoustic_acceleration():
    """No DoA at all (every path blocked), only the BPF: the take-off hover calibrates the
    thrust, and the climb is eq. 4 integrated (the paper's point: dynamics through NLoS).
    The height used to be held at the ground, 1.5 m off, with a sigma of 0.6 m."""
    truth = build_truth((4.0, 4.0, 0.0), [Seg("hover", 2.0), Seg("vertical", 3.5, dz_m=1.5, ramp_s=1.0),
                                          Seg("hover", 3.0)])
    run = synthesize(truth, [placement("a1", (9.0, 0.8, 0.05))], np.random.default_rng(3))
    trk = Tracker(run.arrays, run.drone, speed_of_sound_m_s=run.c_m_s, aids=Aids(takeoff_m=(4.0, 4.0, 0.0)),
                  config=SYNTH_CFG)
    rows = []
    for obs in run.windows:
        e = trk.update(obs[0].t_s, [dataclasses.replace(o, doa=None) for o in obs])
        rows.append((e.t_s, e.position_m[2] - truth.at(e.t_s)[2], e.sigma_m[2], e.motion))
    t, dz, sz = (np.array([r[k] for r in rows]) for k in range(3))
    climb = (t > 2.0) & (t < 5.5)
    assert np.abs(dz[climb]).mean() < 0.2          # measured 0.05 m
    end = t > t[-1] - 1.0
    assert np.abs(dz[end]).max() < 0.3             # measured 0.09 m (1.5 m before)
    assert np.all(np.abs(dz[end]) < 3 * sz[end])
    assert {r[3] for r in rows if r[0] > 3.0 and r[0] < 4.5} == {"vertical"}


# ---------------------------------------------------------------- bad input
def _obs(t, aid="a1", *, bpf=None, doa=None, flags=frozenset()):
    return Observation(t_s=t, array_id=aid, bpf=bpf, doa=doa, level_db=50.0, snr_db=10.0, flags=flags)


def test_all_silent_never_crashes_and_says_so():
    arr = [placement("a1", (0.0, 0.0, 0.0))]
    trk = Tracker(arr, load_drone("dji_mini2"), speed_of_sound_m_s=343.0)
    for k in range(100):
        assert trk.update(0.05 * k, [_obs(0.05 * k, flags=frozenset({"silent"}))]) is None
    s = trk.summary()
    assert s.first_fix_t_s is None
    assert any("hear the drone" in n for n in s.notes)
    assert any("first fix" in n for n in s.notes)


def test_never_los_and_never_hover_report(rng):
    """Erratic DoAs (NLoS) for the whole flight and a drone that never hovers (always two peaks)."""
    arr = [placement("a1", (0.0, 0.0, 0.0))]
    trk = Tracker(arr, load_drone("dji_mini2"), speed_of_sound_m_s=343.0)
    ests = []
    for k in range(200):
        t = 0.05 * k
        doa = DoaEstimate(azimuth_rad=float(rng.uniform(-3, 3)), elevation_rad=float(rng.uniform(0.1, 1.0)), quality=0.3)
        bpf = BpfEstimate(330.0, (322.0, 338.0), (60.0, 60.0), 0.8)
        ests.append(trk.update(t, [_obs(t, bpf=bpf, doa=doa)]))
    assert ests[-1] is not None                   # a (prior) fix after the timeout, then one per update
    assert all(e is not None for e in ests[ests.index(next(e for e in ests if e is not None)):])
    s = trk.summary()
    assert not s.hover_calibrated
    assert any("never seen hovering" in n for n in s.notes)
    assert any("LoS bearing from array a1" in n for n in s.notes)
    assert any("observe the range" in n for n in s.notes)
    assert "could not" in s.report()


def test_input_errors():
    arr = [placement("a1", (0.0, 0.0, 0.0))]
    drone = load_drone("dji_mini2")
    with pytest.raises(TrackingError, match="mode must be 'aim' or 'paper'"):
        Tracker(arr, drone, speed_of_sound_m_s=343.0, mode="best")  # type: ignore[arg-type]
    with pytest.raises(TrackingError, match="speed_of_sound_m_s=34.3"):
        Tracker(arr, drone, speed_of_sound_m_s=34.3)
    with pytest.raises(TrackingError, match="distinct"):
        Tracker(arr + arr, drone, speed_of_sound_m_s=343.0)
    trk = Tracker(arr, drone, speed_of_sound_m_s=343.0)
    with pytest.raises(TrackingError, match="unknown array id 'zz'"):
        trk.update(0.0, [_obs(0.0, "zz")])
    trk.update(1.0, [_obs(1.0)])
    with pytest.raises(TrackingError, match="time went backwards"):
        trk.update(0.5, [_obs(0.5)])
    with pytest.raises(TrackingError, match="two observations from array 'a1'"):
        trk.update(2.0, [_obs(2.0), _obs(2.0)])
    with pytest.raises(TrackingError, match="takeoff_m"):
        Aids(takeoff_m=(1.0, 2.0))  # type: ignore[arg-type]
    with pytest.raises(TrackingError, match="route_m"):
        Aids(route_m=[[0.0, 0.0, 1.0]])
    with pytest.raises(TrackingError, match="altitude_source"):
        Aids(altitude_source=([0.0, 1.0], [1.0]))


def test_track_windows_and_manifest_aids(square_four_arrays, tmp_path):
    from aim_mav.config import load_manifest
    from aim_mav.tracking import aids_from_manifest, track_windows

    run = square_four_arrays
    ests, summary = track_windows(run.arrays, run.drone, run.windows[:200], speed_of_sound_m_s=run.c_m_s)
    assert summary.n_updates == 200 and len(ests) == summary.n_estimates
    assert all(np.all(np.linalg.eigvalsh(e.covariance) > -1e-9) for e in ests)   # PSD covariances
    assert all(np.allclose(e.covariance, e.covariance.T) for e in ests)
    (tmp_path / "a1.wav").write_bytes(b"")
    (tmp_path / "m.yaml").write_text(
        "sample_rate_hz: 48000\ntakeoff_m: [1.0, 2.0, 0.0]\nroute_m: [[1, 2, 0], [1, 2, 1.5], [5, 2, 1.5]]\n"
        "arrays:\n  - {id: a1, geometry: respeaker_6mic, position_m: [0, 0, 0], wav: a1.wav}\n")
    aids = aids_from_manifest(load_manifest(tmp_path / "m.yaml"))
    assert aids.takeoff_m == (1.0, 2.0, 0.0)
    assert np.asarray(aids.route_m).shape == (3, 3)


def test_ragged_and_defective_input_never_crashes(square_four_arrays, rng):
    """Arrays missing from windows, NaN DoAs, NaN/empty BPFs, zero quality: one estimate per
    update after the first fix, finite numbers throughout."""
    run = square_four_arrays
    trk = Tracker(run.arrays, run.drone, speed_of_sound_m_s=run.c_m_s, config=SYNTH_CFG)
    n_fix = 0
    for w, obs in enumerate(run.windows[:400]):
        keep = [o for o in obs if rng.random() > 0.3]
        bad = []
        for o in keep:
            r = rng.random()
            if r < 0.1:
                o = dataclasses.replace(o, doa=DoaEstimate(float("nan"), 0.3, 0.9))
            elif r < 0.2:
                o = dataclasses.replace(o, bpf=BpfEstimate(float("nan")))
            elif r < 0.25:
                o = dataclasses.replace(o, doa=DoaEstimate(0.1, 0.2, 0.0), level_db=float("nan"))
            bad.append(o)
        e = trk.update(obs[0].t_s, bad)
        if e is not None:
            n_fix += 1
            assert np.isfinite(e.position_m).all() and np.isfinite(e.covariance).all()
            assert 0.0 <= e.quality <= 1.0
        elif n_fix:
            pytest.fail("no estimate after the first fix")
    assert n_fix > 300


def test_an_array_with_only_an_occasional_usable_doa_is_reported_nlos(square_one_array):
    """Behind a low obstacle far away a usable DoA comes through now and then: each one used
    to reset the LoS report for ``los_doa_memory_s``. The report now also wants half of the
    recent windows usable (``los_usable_share``; the filter's use of the DoAs is unchanged)."""
    run = square_one_array
    rng = np.random.default_rng(7)
    windows = []
    for obs in run.windows:
        ob = obs[0]
        if 20.0 <= ob.t_s < 26.0 and ob.doa is not None and rng.random() < 0.75:
            ob = dataclasses.replace(ob, doa=dataclasses.replace(ob.doa, quality=0.0))
        windows.append([ob])

    def reported(**cfg):
        trk = Tracker(run.arrays, run.drone, speed_of_sound_m_s=run.c_m_s,
                      config=TrackerConfig(el_bias_table_deg=(), **cfg))
        los, pos = [], []
        for obs in windows:
            e = trk.update(obs[0].t_s, obs)
            if 21.0 <= obs[0].t_s < 26.0:
                los.append(trk.los_by_array()["a1"])
            if e is not None:
                pos.append(e.position_m)
        return np.mean(los), np.array(pos)

    share_los, pos = reported()
    share_los_off, pos_off = reported(los_usable_share=0.0)
    assert share_los < 0.2            # (measured 0.04)
    assert share_los_off > 0.35       # one usable DoA in four kept the old report LoS half the time (0.51)
    assert np.array_equal(pos, pos_off)


def test_a_path_grazing_an_edge_is_reported_nlos_by_its_level(square_one_array):
    """A path grazing an obstacle's edge keeps its direction but loses >= 4.8 dB (Maekawa
    at zero detour): from 20 to 26 s the level drops 5 dB with every DoA as it was. The
    report reads NLoS there (``los_shadow_db``), not at a 4 dB rise for 3 s and its end
    (the rotors' loudness in a climb), nor after the drop ends; the track is the same either way."""
    run = square_one_array
    windows = []
    for obs in run.windows:
        ob = obs[0]
        if 20.0 <= ob.t_s < 26.0:
            ob = dataclasses.replace(ob, level_db=ob.level_db - 5.0)
        elif 10.0 <= ob.t_s < 13.0:
            ob = dataclasses.replace(ob, level_db=ob.level_db + 4.0)
        windows.append([ob])

    def reported(**cfg):
        trk = Tracker(run.arrays, run.drone, speed_of_sound_m_s=run.c_m_s,
                      config=TrackerConfig(el_bias_table_deg=(), **cfg))
        shadow, loud, after, pos = [], [], [], []
        for obs in windows:
            e = trk.update(obs[0].t_s, obs)
            t, los = obs[0].t_s, trk.los_by_array()["a1"]
            (shadow if 21.0 <= t < 26.0 else loud if 10.0 <= t < 16.0 else after if 28.0 <= t < 40.0 else []).append(los)
            if e is not None:
                pos.append(e.position_m)
        return np.mean(shadow), np.mean(loud), np.mean(after), np.array(pos)

    shadow, loud, after, pos = reported()
    shadow_off, loud_off, after_off, pos_off = reported(los_shadow_db=0.0)
    assert shadow < 0.1                 # (measured 0.00)
    # without the level test the DoAs read LoS at first; the level then pulls the range
    # out and the elevation disagrees now and then (0.74)
    assert shadow_off > 0.6
    # (1.00 without the test; with it one window, 0.7 s after the rise ends: the stiff source
    # level took the rise as range, and the range comes back over a few windows)
    assert loud > 0.95 and (loud_off - loud) * 120 <= 1.0 + 1e-9
    assert after == after_off           # the shadow ends with the drop
    assert np.array_equal(pos, pos_off)


SEED_EDGE = 20261217


def test_a_bearing_round_an_edge_does_not_pull_the_track_while_another_array_hears_it():
    """The warehouse's north aisle, in miniature: the drone flies along array A's line of
    sight (A's bearing does not tell how far it has come), past the edge of an obstacle that
    hides it from array B. For 2 s B's DoA still comes, round the edge: it points at the
    edge and is 6 dB down (Maekawa at grazing: >= 4.8 dB); then B goes deaf. Taken as a LoS
    bearing it drags the track back toward the edge; ``los_drop_db`` marks those windows
    NLoS while A is heard at its usual level. (A lone array's bearing is kept.)"""
    segs = [Seg("hover", 1.0), Seg("vertical", 3.0, dz_m=1.2, ramp_s=1.0), Seg("hover", 2.0),
            Seg("horizontal", 10.0, move_m=(12.0, 0.0), ramp_s=1.2), Seg("hover", 2.0)]
    truth = build_truth((2.0, 2.0, 0.3), segs)
    arrays = [placement("a", (-10.0, 2.3, 0.05)), placement("b", (6.0, -5.0, 0.05))]
    run = synthesize(truth, arrays, np.random.default_rng(SEED_EDGE))
    t_edge = 10.5                                  # the drone passes the edge at x ~ 8.5
    c_b = np.array(arrays[1].position_m)
    d = truth.at(t_edge) - c_b
    az_edge, el_edge = float(np.arctan2(d[1], d[0])), float(np.arctan2(d[2], np.hypot(d[0], d[1])))
    rng = np.random.default_rng(SEED_EDGE + 1)
    windows = []
    for obs in run.windows:
        a, b = obs
        t = b.t_s
        if t_edge <= t < t_edge + 2.0 and b.doa is not None:
            doa = DoaEstimate(az_edge + rng.normal(0, 0.01), el_edge + rng.normal(0, 0.01), 0.3, b.doa.sharpness,
                              b.doa.residual_s)
            b = dataclasses.replace(b, doa=doa, level_db=b.level_db - 6.0)
        elif t >= t_edge + 2.0:
            b = dataclasses.replace(b, doa=None, level_db=b.level_db - 15.0)
        windows.append([a, b])

    def transit_error(**cfg) -> float:
        trk = Tracker(run.arrays, run.drone, speed_of_sound_m_s=run.c_m_s,
                      config=dataclasses.replace(SYNTH_CFG, **cfg))
        err = []
        for obs in windows:
            e = trk.update(obs[0].t_s, obs)
            if e is not None and t_edge + 0.5 <= e.t_s < t_edge + 2.5:
                err.append(np.linalg.norm(np.array(e.position_m) - truth.at(e.t_s)))
        return float(np.mean(err))

    with_rule, without = transit_error(), transit_error(los_drop_db=0.0)
    assert without > 1.5                  # (measured 2.00 m)
    assert with_rule < 0.6                # (measured 0.25 m; seeds SEED_EDGE - 6 .. - 1: 0.28-0.57 m on
                                          # five, 1.03 on one, against 1.96-2.03 without)


def _speed_updates(run: SynthRun, monkeypatch, **config) -> int:
    """How many windows the filter took the acoustic |v_h| (eq. 3) as a pseudo-measurement."""
    from aim_mav.tracking.aim_filter import AimFilter

    calls = []
    real = AimFilter.speed
    monkeypatch.setattr(AimFilter, "speed", lambda self, *a, **k: (calls.append(1), real(self, *a, **k))[1])
    trk = Tracker(run.arrays, run.drone, speed_of_sound_m_s=run.c_m_s,
                  config=TrackerConfig(el_bias_table_deg=(), **config))
    for obs in run.windows:
        trk.update(obs[0].t_s, obs)
    monkeypatch.undo()
    return len(calls)


def test_the_acoustic_speed_is_for_a_site_of_one_array(square_one_array, monkeypatch):
    """Eq. 3's speed reads low in forward flight (1.6 m/s for 2 m/s on the warehouse renders).
    With one array it is the radial cue of a leg; at a site of several it only held the track
    behind while a single array was in LoS (warehouse tuning renders, region C 0.41 -> 0.25 m
    mean without it), so it is not applied there even when three of four arrays are blocked."""
    from tests.tracking.conftest import SEED, corners_4

    one_in_los = synthesize(square_flight(10.0), corners_4(), np.random.default_rng(SEED + 3),
                            nlos={a: [(8.0, 40.0)] for a in ("a2", "a3", "a4")})
    assert _speed_updates(square_one_array, monkeypatch) > 50
    assert _speed_updates(one_in_los, monkeypatch, speed_max_site_arrays=4) > 50   # the case exists
    assert _speed_updates(one_in_los, monkeypatch) == 0


def _leg_with_a_deaf_stretch(route: bool, one_family: bool):
    """One array; a 12 m leg at 1.85 m/s whose every DoA is lost from 9.5 to 12.5 s (a rack
    between the drone and the array), the BPF still heard. ``route``: the flight's route is
    an aid (else the take-off point only). ``one_family``: the rotors then show one BPF family
    0.25 % above hover (the warehouse renders' cruise). Returns (deaf interval, per-update rows
    (t, motion, 3-D error, |sigma|), tracker)."""
    truth = build_truth((2.0, 2.0, 0.0), [Seg("hover", 1.5), Seg("vertical", 3.0, dz_m=1.5, ramp_s=1.0),
                                          Seg("hover", 1.5), Seg("horizontal", 8.0, move_m=(12.0, 0.0), ramp_s=1.5),
                                          Seg("hover", 4.0)])
    run = synthesize(truth, [placement("a1", (8.0, -6.0, 0.05))], np.random.default_rng(5))
    aids = Aids(takeoff_m=(2.0, 2.0, 0.0),
                route_m=[(2.0, 2.0, 0.0), (2.0, 2.0, 1.5), (14.0, 2.0, 1.5)] if route else None)
    trk = Tracker(run.arrays, run.drone, speed_of_sound_m_s=run.c_m_s, aids=aids, config=SYNTH_CFG)
    deaf = (9.5, 12.5)
    rows = []
    for obs in run.windows:
        t = obs[0].t_s
        if deaf[0] <= t < deaf[1]:
            bpf = obs[0].bpf
            if one_family:
                f = math.sqrt(sum(p * p for p in bpf.peaks_hz) / len(bpf.peaks_hz)) * 1.0025
                bpf = BpfEstimate(f, (f,), (60.0,), 0.9)
            obs = [dataclasses.replace(o, doa=None, bpf=bpf) for o in obs]
        e = trk.update(t, obs)
        d = np.asarray(e.position_m) - truth.at(e.t_s)
        rows.append((e.t_s, e.motion, float(np.linalg.norm(d)), float(np.linalg.norm(e.sigma_m))))
    return deaf, rows, trk


def test_a_leg_flown_on_without_any_doa_stays_horizontal():
    """On a route, the deaf stretch showing one BPF family: Table 1 alone read it as a climb
    (one peak, the DoA last seen moving); the track still moves along the leg (the route's
    dead reckoning), so the class stays horizontal."""
    deaf, rows, _ = _leg_with_a_deaf_stretch(route=True, one_family=True)
    classes = [r[1] for r in rows if deaf[0] + 0.3 <= r[0] < deaf[1]]
    assert len(classes) >= 50
    assert classes.count("horizontal") >= 0.9 * len(classes)     # 55 of 55 when written (8 before)


def test_a_track_coasting_without_any_doa_says_how_little_it_knows():
    """Without a route or any DoA the track used to be pulled to v_xy = 0 by a pseudo-
    measurement every window: it stopped within 0.5 s and its sigma stayed at 0.8 m while the
    drone flew 5.4 m on; back in LoS its bearings were gated out for 2 s and the track
    re-acquired at 7 m of error. Now the velocity relaxes (Ornstein-Uhlenbeck) without
    shrinking the covariance: the sigma covers the error, and the bearings that come back
    pull the track in."""
    deaf, rows, trk = _leg_with_a_deaf_stretch(route=False, one_family=False)
    gap = [r for r in rows if deaf[0] <= r[0] < deaf[1]]
    assert max(r[2] / r[3] for r in gap) < 1.0    # error within |sigma|: 0.53 of it (5.55 times it before)
    after = [r for r in rows if deaf[1] + 1.0 <= r[0] < deaf[1] + 3.0]
    assert max(r[2] for r in after) < 1.0         # back in LoS: 0.85 m at worst (7.0 m before)
    assert not trk.summary().notes                # no re-acquisition


def _edited(run: SynthRun, edit) -> list:
    """``run``'s windows, each observation with a DoA from 15 to 19.5 s replaced by
    ``edit(window_index, observation)``."""
    return [[edit(k, ob) if 15.0 <= ob.t_s < 19.5 and ob.doa is not None else ob for ob in obs]
            for k, obs in enumerate(run.windows)]


def _mean_error_16_to_19_5_s(run: SynthRun, windows, **cfg) -> float:
    """Mean 3-D error of the default tracker (take-off aid) on ``windows`` from 16 to 19.5 s."""
    trk = Tracker(run.arrays, run.drone, speed_of_sound_m_s=run.c_m_s, aids=takeoff(run),
                  config=TrackerConfig(el_bias_table_deg=(), **cfg))
    out = []
    for obs in windows:
        e = trk.update(obs[0].t_s, obs)
        if e is not None and 16.0 <= e.t_s < 19.5:
            out.append(np.linalg.norm(np.asarray(e.position_m) - run.truth.at(e.t_s)))
    return float(np.mean(out))


def test_a_shadowed_array_lends_only_its_azimuth(square_four_arrays):
    """Four arrays; from 15 to 19.5 s the others hear no DoA and array a2 hears the drone
    round an obstacle's top: its level 6 dB down, its elevation 4 deg too high, its azimuth
    as it was (a path over an edge keeps the azimuth). No other array is heard at its usual
    level, so the level-drop rule cannot set a2 aside; while a2's source level sits below
    its LoS reference (``los_shadow_db``) only its azimuth is used, and the elevation's pull
    toward the array is gone."""
    run = square_four_arrays

    def edit(k, ob):
        if ob.array_id != "a2":
            return dataclasses.replace(ob, doa=None)
        doa = dataclasses.replace(ob.doa, elevation_rad=ob.doa.elevation_rad + math.radians(4.0))
        return dataclasses.replace(ob, doa=doa, level_db=ob.level_db - 6.0)

    windows = _edited(run, edit)
    with_rule = _mean_error_16_to_19_5_s(run, windows)
    without = _mean_error_16_to_19_5_s(run, windows, shadow_az_only=False)
    assert with_rule < 0.7 * without, (with_rule, without)     # measured 0.24 m, 2.56 m without


def test_an_array_first_heard_round_an_edge_is_shadowed_by_the_others_level(square_four_arrays):
    """From 15 to 19.5 s a2 hears the drone in LoS along its leg (its ray runs nearly along
    it: the position along the leg is weak), a1 and a3 hear nothing, and a4, never heard
    before, hears it round an edge: a steady DoA at the edge (where the drone will be at 18 s)
    6 dB below the level a LoS array would hear. a4 has no LoS level of its own to fall from;
    its reference starts from a2's (``los_shadow_peers``), so it is shadowed from its first
    window and its bearings are set aside: 0.08 m, 0.53 m when a4's reference starts from its
    own first level."""
    run = square_four_arrays
    a4 = run.arrays[3]
    edge = run.truth.at(18.0)
    u = a4.rotation.T @ (edge - np.asarray(a4.position_m, float))
    u /= np.linalg.norm(u)
    rng = np.random.default_rng(3)

    def window(obs):
        out = []
        for ob in obs:
            if ob.array_id == "a4" and ob.t_s < 15.0:
                ob = dataclasses.replace(ob, doa=None)                      # never heard before
            elif ob.array_id == "a4" and ob.t_s < 19.5 and ob.doa is not None:
                doa = dataclasses.replace(ob.doa, azimuth_rad=math.atan2(u[1], u[0]) + rng.normal(0.0, 0.005),
                                          elevation_rad=math.asin(u[2]) + rng.normal(0.0, 0.005))
                ob = dataclasses.replace(ob, doa=doa, level_db=ob.level_db - 6.0)
            elif ob.array_id in ("a1", "a3") and 15.0 <= ob.t_s < 19.5:
                ob = dataclasses.replace(ob, doa=None)
            out.append(ob)
        return out

    windows = [window(obs) for obs in run.windows]
    with_peers = _mean_error_16_to_19_5_s(run, windows)
    without = _mean_error_16_to_19_5_s(run, windows, los_shadow_peers=False)
    assert with_peers < 0.5 * without, (with_peers, without)     # measured 0.08 m, 0.53 m without


def test_an_array_heard_only_now_and_then_lends_only_its_azimuth(square_four_arrays):
    """Four arrays; from 15 to 19.5 s a1 hears the drone in every window, a3 and a4 hear no
    DoA, and a2 hears it in one window of five (too few DoAs for its window statistics: the
    edge of its view), its elevation 5 deg too high, at its usual level (so the shadow rule
    does not apply). While another array hears the drone steadily, such a bearing lends only
    its azimuth."""
    run = square_four_arrays

    def edit(k, ob):
        if ob.array_id == "a1":
            return ob
        if ob.array_id == "a2" and k % 5 == 0:
            return dataclasses.replace(ob, doa=dataclasses.replace(
                ob.doa, elevation_rad=ob.doa.elevation_rad + math.radians(5.0)))
        return dataclasses.replace(ob, doa=None)

    windows = _edited(run, edit)
    with_rule = _mean_error_16_to_19_5_s(run, windows)
    without = _mean_error_16_to_19_5_s(run, windows, sporadic_az_only=False)
    assert with_rule < 0.7 * without, (with_rule, without)     # measured 0.13 m, 0.29 m without


_NO_CONSIDER = {"consider_el_bias_deg": (), "consider_height_m": 0.0, "consider_az_bias_deg": 0.0}


def _biased_doa(run: SynthRun, *, el_deg: float = 0.0, az_deg: float = 0.0, array: int = 0) -> None:
    """Add a steady bias to every DoA of ``run``'s array number ``array`` (in place)."""
    for obs in run.windows:
        if obs[array].doa is not None:
            obs[array] = dataclasses.replace(obs[array], doa=dataclasses.replace(
                obs[array].doa, elevation_rad=obs[array].doa.elevation_rad + math.radians(el_deg),
                azimuth_rad=obs[array].doa.azimuth_rad + math.radians(az_deg)))


def _reported(run: SynthRun, aids: Aids, **config) -> list:
    trk = Tracker(run.arrays, run.drone, speed_of_sound_m_s=run.c_m_s, aids=aids,
                  config=TrackerConfig(el_bias_table_deg=(), **config))
    return [e for obs in run.windows if (e := trk.update(obs[0].t_s, obs)) is not None]


def _covered(run: SynthRun, ests) -> float:
    """Share of the estimates whose error lies inside their own reported 95 % ellipsoid."""
    return ellipsoid_coverage(ests, types.SimpleNamespace(position_at=run.truth.at))


@pytest.mark.parametrize("seed", [4, 5])
def test_one_array_reports_the_doa_biases_it_cannot_estimate(seed):
    """A steady elevation bias (0.3 deg: what the ceiling's reflection leaves after the bias
    table) moves a one-array range by r_h dEl / (sin el cos el) for the whole flight, a
    steady azimuth bias (0.25 deg) moves the track across the range, and the height hold
    repeats one pseudo-measurement every window: the filter's own covariance covered the
    error in 13 % / 35 % of the windows (seeds 4, 5). The reported covariance adds the three
    as slow biases (``consider_el_bias_deg``, ``consider_az_bias_deg``,
    ``consider_height_m``): 82 % / 90 % (without the azimuth's 67 % / 81 %). The track
    itself is the same."""
    run, _ = one_array_run(square_flight(10.0, start=(1.0, 1.0, 0.3), descend=False), seed, position_m=(14.0, -3.0, 0.05))
    _biased_doa(run, el_deg=0.3, az_deg=0.25)
    aids = Aids(takeoff_m=(1.0, 1.0, 0.3))
    plain, honest = _reported(run, aids, **_NO_CONSIDER), _reported(run, aids)
    assert [e.position_m for e in plain] == [e.position_m for e in honest]
    covered = _covered(run, plain), _covered(run, honest)
    assert covered[0] < 0.5 and covered[1] > 0.8, covered


def test_along_a_route_the_doa_biases_count_only_along_the_segment():
    """A route holds a one-array track across its segment (the pull of ``route_sigma_m``),
    so the DoA biases the reported covariance adds lie along the current segment: across it
    the reported covariance is the filter's own, plus the held height's variance."""
    truth = square_flight(10.0, start=(1.0, 1.0, 0.3), descend=False)
    run, _ = one_array_run(truth, 4, position_m=(14.0, -3.0, 0.05))
    route = [(1.0, 1.0, 0.3), (1.0, 1.0, 1.5), (11.0, 1.0, 1.5), (11.0, 11.0, 1.5), (1.0, 11.0, 1.5), (1.0, 1.0, 1.5)]
    aids = Aids(takeoff_m=route[0], route_m=route)
    plain, honest = _reported(run, aids, **_NO_CONSIDER), _reported(run, aids)
    assert [e.position_m for e in plain] == [e.position_m for e in honest]
    added = np.array([np.asarray(b.covariance)[:3, :3] - np.asarray(a.covariance)[:3, :3] for a, b in zip(plain, honest)])
    # the first leg (x from 1 to 11 at y = 1): along it the biases add metres, across it nothing
    t = np.array([e.t_s for e in honest])
    leg = np.array([abs(run.truth.at(x)[1] - 1.0) < 0.05 and 3.0 < run.truth.at(x)[0] < 9.0 for x in t])
    assert leg.sum() > 50
    assert np.all(added[leg, 0, 0] > 0.01)                                   # along x
    assert np.allclose(added[leg, 1, 1], 0.0, atol=1e-9)                     # across: y
    assert np.allclose(added[leg, 2, 2], 0.12**2, atol=1e-9)                 # the held height's


def test_several_arrays_report_their_doa_biases_as_far_as_their_bearings_decide_the_track():
    """Two arrays 7-25 m from a 10 m square, each DoA with a steady bias (what reflections
    leave near the horizon: 0.5 / -0.4 deg of azimuth, 1.5 / -1.2 deg of elevation): the
    filter takes 20 bearings a second from each as independent, and the height it holds
    as exact, so its covariance covered the error in 5 % of the windows (seed 11; 3-5 % on
    seeds 11-13). The reported covariance adds each array's biases through the filter's own
    gains, the held height's included (``consider_doa_az_bias_deg``,
    ``consider_doa_el_bias_deg``): 99 % (98-100 %). The track itself is the same."""
    truth = square_flight(10.0, start=(1.0, 1.0, 0.3), descend=False)
    run = synthesize(truth, [placement("a1", (-5.0, -5.0, 0.05)), placement("a2", (17.0, 17.0, 0.05))],
                     np.random.default_rng(SEED_BIASED_PAIR))
    _biased_doa(run, az_deg=0.5, el_deg=1.5, array=0)
    _biased_doa(run, az_deg=-0.4, el_deg=-1.2, array=1)
    aids = Aids(takeoff_m=(1.0, 1.0, 0.3))
    plain = _reported(run, aids, consider_doa_az_bias_deg=(), consider_doa_el_bias_deg=())
    honest = _reported(run, aids)
    assert [e.position_m for e in plain] == [e.position_m for e in honest]
    covered = _covered(run, plain), _covered(run, honest)
    assert covered[0] < 0.5 and covered[1] > 0.9, covered


SEED_BIASED_PAIR = 11


@pytest.mark.parametrize("table", [((10.0, 1.0), (5.0, 0.5)), ((10.0, 1.0), (12.0,)), (("a", 1.0),), ((10.0, math.nan),)])
def test_a_bad_consider_table_is_refused(square_one_array, table):
    with pytest.raises(TrackingError, match="consider_el_bias_deg"):
        Tracker(square_one_array.arrays, square_one_array.drone, speed_of_sound_m_s=343.0,
                config=TrackerConfig(consider_el_bias_deg=table))
