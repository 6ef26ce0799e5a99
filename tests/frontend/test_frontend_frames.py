"""Frames: windows, hops, centre time stamps, short audio."""

import numpy as np
import pytest

from aim_mav.errors import AudioFormatError
from aim_mav.frontend import iter_frames


def test_frames_are_centred_on_the_recording_clock():
    x = np.arange(2 * 48000, dtype=float)[None, :].repeat(6, axis=0)
    frames = list(iter_frames(x, 48000, window_s=0.05, hop_s=0.025, t0_s=10.0))
    assert len(frames) == (96000 - 2400) // 1200 + 1
    t0, f0 = frames[0]
    assert f0.shape == (6, 2400)
    assert t0 == pytest.approx(10.025, abs=1e-12)
    t3, f3 = frames[3]
    assert t3 == pytest.approx(10.025 + 3 * 0.025, abs=1e-12)
    assert f3[0, 0] == 3 * 1200  # the samples are the right ones


def test_trailing_partial_window_is_dropped_and_1d_is_one_mic():
    frames = list(iter_frames(np.zeros(2400 * 3 + 100), 48000))
    assert len(frames) == 3 and frames[0][1].shape == (1, 2400)


def test_audio_shorter_than_one_window_is_a_clear_error():
    with pytest.raises(AudioFormatError, match=r"2000 samples.*one window needs 2400"):
        list(iter_frames(np.zeros((6, 2000)), 48000))


def test_short_audio_allowed_yields_it_once():
    (t, f), = list(iter_frames(np.zeros((6, 2000)), 48000, allow_short=True))
    assert f.shape == (6, 2000) and t == pytest.approx(1000 / 48000)


@pytest.mark.parametrize("kw,msg", [({"window_s": 0.0}, "window_s=0.0"), ({"hop_s": -1.0}, "hop_s=-1.0")])
def test_bad_window_or_hop_is_a_clear_error(kw, msg):
    with pytest.raises(AudioFormatError, match=msg):
        list(iter_frames(np.zeros((2, 4800)), 48000, **kw))


def test_bad_shape_is_a_clear_error():
    with pytest.raises(AudioFormatError, match=r"must be \(n_mics, n_samples\)"):
        list(iter_frames(np.zeros((2, 3, 4800)), 48000))
