"""MotionClassifier on synthetic window sequences: the tilt hint against BPF glitches, the
sequence rule, the yaw rule (and that the filter does not act on its label)."""

from __future__ import annotations

import numpy as np

from aim_mav.tracking import Aids, Tracker, TrackerConfig
from aim_mav.tracking.motion import MotionClassifier, MotionConfig
from tests.tracking.synth import Seg, build_truth, placement, synthesize


def _run(clf: MotionClassifier, ratios, *, n_peaks=None, stable=True, az=False, el=False):
    out = []
    for k, r in enumerate(ratios):
        npk = 1 if n_peaks is None else int(n_peaks[k])
        out.append(clf.update(npk, stable, float(r), az, el))
    return np.array(out)


def test_in_place_yaw_with_bpf_glitches_stays_yaw():
    # the rotors split at once in a yaw and S stays S_h (+-0.2 % per 50 ms window on the
    # renders' two-peak windows); a glitch window now and then has S off by +60 %: in a mean
    # of three it reads as a tilt (a horizontal start), and the sequence rule would hold that
    rng = np.random.default_rng(17)
    n = 60
    ratios = 1.0 + rng.normal(0.0, 0.002, n)
    ratios[[10, 35]] = 1.6
    got = _run(MotionClassifier(), ratios, n_peaks=np.full(n, 2), stable=True)
    assert np.all(got[3:] == "yaw"), got


def test_a_real_tilt_still_reads_horizontal():
    # a horizontal start at several peaks: S/S_h - 1 of ~1 % in every window (> tilt_ratio)
    rng = np.random.default_rng(18)
    ratios = 1.01 + rng.normal(0.0, 0.002, 30)
    got = _run(MotionClassifier(), ratios, n_peaks=np.full(30, 2), stable=True)
    assert np.all(got[5:] == "horizontal"), got


def test_a_climb_turns_into_a_yaw_only_through_hover():
    """Sequence rule: two peaks at a still DoA right after a climb are no yaw (the drone
    brakes first); after a hover they are. Read as "yaw" mid-leg, the ZUPT stopped the track
    (3-array warehouse renders, tuning seeds 0-3: mean 0.82 -> 0.69 m with the rule)."""
    clf = MotionClassifier()
    climb = [clf.update(1, False, 1.02, False, True) for _ in range(6)]
    assert climb[-1] == "vertical"
    still_two_peaks = [clf.update(2, True, 1.0, False, False) for _ in range(6)]
    assert all(m == "vertical" for m in still_two_peaks), still_two_peaks
    hover = [clf.update(1, True, 1.0, False, False) for _ in range(6)]
    assert hover[-1] == "hover"
    yaw = [clf.update(2, True, 1.0, False, False) for _ in range(6)]
    assert yaw[-1] == "yaw"


def _yaw_windows(rng, n_hover=30, n_yaw=50):
    """Per-window (n_peaks, S/S_h, split) of a hover and then an in-place yaw, as the renders
    show them (turn flights, tuning seeds 0-5): the yaw's torque splits the families by 5-10 %
    for ~0.4 s, then the steady yaw holds ~2.5 %, which the front end mostly cannot resolve
    (runs of one family whose S is off by 2-3 % either way); S/S_h stays within +-0.5 % on
    the two-family windows."""
    rows = [(1, 1.0 + rng.normal(0.0, 0.003), None) for _ in range(n_hover)]
    for k in range(n_yaw):
        if k < 8:
            rows.append((2, 1.0 + rng.normal(0.0, 0.002), 0.09 - 0.005 * k))
        elif k % 5 == 0:
            rows.append((2, 1.0 + rng.normal(0.002, 0.002), 0.025))
        else:
            rows.append((1, 1.0 + rng.choice([-0.03, -0.02, 0.02, 0.03]), None))
    return rows


def _labels(clf: MotionClassifier, rows, *, az=False, el=False):
    out, filt = [], []
    for npk, r, split in rows:
        m = clf.update(npk, True, r, az, el, False, split)
        filt.append(m)
        out.append(clf.label(m))
    return np.array(out), np.array(filt)


def test_a_yaw_is_labelled_from_its_rotor_split_at_hover_thrust():
    """The yaw rule: two families split by >= 3.5 % at hover thrust, from a hover, at a still
    DoA, label a yaw, and a split of >= 2 % keeps the label through the one-family windows whose
    S glitches (which the thrust hint reads as a climb: the renders' in-place yaws were labelled
    right in 27 % of their windows, 84 % with the rule)."""
    rng = np.random.default_rng(21)
    rows = _yaw_windows(rng)
    label, filt = _labels(MotionClassifier(), rows)
    assert np.all(label[:30] == "hover"), label[:30]
    assert np.mean(label[31:] == "yaw") > 0.95, label[30:]
    # the filter's class is the one it had without the rule (see test_..._never_stops_a_track)
    _, filt_off = _labels(MotionClassifier(MotionConfig(yaw_split=0.0)), rows)
    assert np.array_equal(filt, filt_off)
    assert np.mean(filt[31:] == "yaw") < 0.6, filt[30:]   # the glitches flip it without the rule


def test_no_yaw_label_where_the_doa_moves_or_the_thrust_shows_a_tilt():
    rng = np.random.default_rng(22)
    rows = _yaw_windows(rng)
    # yawing while flying: the azimuth moves, and truth calls it horizontal flight
    label, _ = _labels(MotionClassifier(), rows, az=True)
    assert not np.any(label == "yaw")
    # a horizontal start from a hover: split families with S 1 % up (the tilt)
    tilt = [(1, 1.0, None)] * 20 + [(2, 1.01 + rng.normal(0.0, 0.001), 0.05)] * 20
    label, _ = _labels(MotionClassifier(), tilt)
    assert not np.any(label == "yaw")


def test_the_yaw_label_never_stops_a_track():
    """A leg flown straight away from the only array, from a hover, keeps its DoA still and
    (in the synthetic rotor model) splits the families by 4 % at hover thrust: to the yaw rule
    it is a yaw. Were the filter to take that label (a zero-velocity update), the track would
    stand still while the drone flies on (tried: 3.7 m mean, 7.5 m at the leg's end, seeds 1
    and 2). The filter runs on the class it had without the rule; the label alone says yaw."""
    start = (2.0, 3.0, 0.3)
    segs = [Seg("hover", 1.0), Seg("vertical", 3.0, dz_m=1.2, ramp_s=1.0), Seg("hover", 2.0),
            Seg("horizontal", 9.0, move_m=(8.0, 0.0), ramp_s=1.2), Seg("hover", 2.0)]
    run = synthesize(build_truth(start, segs), [placement("a1", (-14.0, 3.0, 0.05))], np.random.default_rng(1))
    tracks = {}
    for split in (0.0, MotionConfig().yaw_split):
        trk = Tracker(run.arrays, run.drone, speed_of_sound_m_s=run.c_m_s, aids=Aids(takeoff_m=start),
                      config=TrackerConfig(el_bias_table_deg=(), motion=MotionConfig(yaw_split=split)))
        tracks[split] = [e for obs in run.windows if (e := trk.update(obs[0].t_s, obs)) is not None]
    off, on = tracks[0.0], tracks[MotionConfig().yaw_split]
    assert sum(e.motion == "yaw" for e in on) > 100          # the rule does read the leg as a yaw
    assert [e.position_m for e in on] == [e.position_m for e in off]
    err = [np.linalg.norm(np.array(e.position_m) - run.truth.at(e.t_s)) for e in on if e.t_s > 6.0]
    assert np.max(err) < 2.0, np.max(err)                   # measured 1.36 m (0.60 mean)
