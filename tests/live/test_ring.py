"""The capture ring on its own: wrap-around, overwrite detection, block arrival times."""

from __future__ import annotations

import numpy as np
import pytest

from aim_mav.audio.ring import CaptureRing


def blocks(rng, n_blocks: int, block: int, n_ch: int) -> np.ndarray:
    """int16 frames [shape=(n_blocks*block, n_ch)], sounddevice's layout."""
    return rng.integers(-30000, 30000, size=(n_blocks * block, n_ch), dtype=np.int16)


def test_wraparound_reads_are_exact_channels_first(rng):
    ring = CaptureRing(8, 1000, dtype=np.int16)
    x = blocks(rng, 7, 300, 8)  # 2100 frames through a 1000-frame ring: wraps twice
    chans = [0, 1, 2, 3, 4, 5]
    for k in range(7):
        ring.write(x[k * 300 : (k + 1) * 300], arrival_s=10.0 + k)
        w = ring.written
        # the newest 600 frames (a range that wraps for several k) read back exactly
        start = max(0, w - 600)
        got = ring.read(start, w - start, chans)
        np.testing.assert_array_equal(got, x[start:w, chans].T)
    assert ring.written == 2100 and ring.n_blocks == 7 and ring.max_block == 300


def test_overwritten_range_is_refused(rng):
    ring = CaptureRing(2, 1000, dtype=np.int16)
    x = blocks(rng, 5, 250, 2)
    for k in range(5):
        ring.write(x[k * 250 : (k + 1) * 250], arrival_s=float(k))
    # 1250 written; frames below written + max_block - capacity = 500 may be overwritten
    assert ring.oldest_safe() == 500
    assert ring.read(499, 100, [0, 1]) is None
    np.testing.assert_array_equal(ring.read(500, 100, [1, 0]), x[500:600, [1, 0]].T)
    with pytest.raises(ValueError, match="cannot be read from a ring of 1000"):
        ring.read(600, 800, [0])


def test_arrival_time_is_that_of_the_block_holding_the_last_sample(rng):
    ring = CaptureRing(1, 4800, dtype=np.float32)
    for k in range(10):
        ring.write(np.zeros((480, 1), np.float32), arrival_s=100.0 + 0.01 * k)
    t, hint = ring.arrival_of(2400)           # ends exactly at block 4's end
    assert t == pytest.approx(100.04) and hint == 4
    t, hint = ring.arrival_of(2401, hint)     # one sample into block 5
    assert t == pytest.approx(100.05) and hint == 5
    t, _ = ring.arrival_of(4801, hint)        # not arrived yet
    assert np.isnan(t)


def test_bad_ring_sizes():
    with pytest.raises(ValueError, match="n_channels=0 must be at least 1"):
        CaptureRing(0, 100)
    with pytest.raises(ValueError, match="capacity_frames=1 must be at least 2"):
        CaptureRing(2, 1)
