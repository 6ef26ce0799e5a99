"""MotionClassifier on synthetic window sequences: the tilt hint against BPF glitches, the
sequence rule."""

from __future__ import annotations

import numpy as np

from aim_mav.tracking.motion import MotionClassifier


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
