"""Live capture through PortAudio from fake ALSA arrays fed in real time from a recording.

Truth is the seeded recording written into the device: captured windows must be exactly
its samples (int16 in, int16 out: tolerance zero), in geometry order through the channel
map, on the hop grid of the capture clock.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from aim_mav.audio.live import ArrayCapture, CaptureGap, CaptureWindow, SiteCapture
from tests.live.harness import BLOCK, RATE_HZ, Feed, make_signal, placement


def collect(source, seconds: float, *, until=None):
    """Windows and gaps from ``source`` for ``seconds`` of wall time."""
    wins, gaps = [], []
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        item = source.next(timeout_s=0.1)
        if isinstance(item, CaptureWindow):
            wins.append(item)
        elif isinstance(item, CaptureGap):
            gaps.append(item)
        if until is not None and until(wins, gaps):
            break
    return wins, gaps


def expected(src: np.ndarray, channels, start: int, n: int) -> np.ndarray:
    return src[list(channels), start : start + n].astype(np.float64) / 32768.0


@pytest.mark.parametrize(
    "device, geometry, n_dev, mics",
    [
        ("aimtest_seeed8mic", "respeaker_6mic", 8, (0, 1, 2, 3, 4, 5)),
        ("aimtest_respeaker_usb", "respeaker_usb_v2", 6, (1, 2, 3, 4)),
    ],
)
def test_capture_is_sample_exact_in_channel_order(fake_arrays, rng, device, geometry, n_dev, mics):
    src = make_signal(rng, n_dev, 2.0)
    with Feed(fake_arrays[device], src):
        cap = ArrayCapture(placement(device, geometry), window_s=0.05, hop_s=0.05)
        assert cap.n_open == n_dev
        with cap:
            wins, gaps = collect(cap, 1.0)
    assert not gaps
    assert len(wins) >= 15  # ~20 at real time; the 2-core CI box may be slow
    got = np.concatenate([w.frame for w in wins], axis=1)
    assert got.shape == (len(mics), 2400 * len(wins))
    np.testing.assert_array_equal(got, expected(src, mics, 0, got.shape[1]))
    # channel order independently of exact equality: each captured row correlates best
    # with its own source channel (zero lag)
    ref = src.astype(np.float64) / 32768.0
    for row, ch in enumerate(mics):
        corr = ref[:, : got.shape[1]] @ got[row]
        assert int(np.argmax(corr)) == ch


def test_windows_on_hop_grid_with_capture_timestamps(fake_arrays, rng):
    """50 ms windows every 25 ms: t_s = (k hop + window/2)/fs exactly; arrival times
    non-decreasing and, fed at real time, spaced by the hop on the host clock."""
    src = make_signal(rng, 8, 2.0)
    with Feed(fake_arrays["aimtest_seeed8mic"], src):
        with ArrayCapture(placement("aimtest_seeed8mic"), window_s=0.05, hop_s=0.025) as cap:
            wins, gaps = collect(cap, 1.0)
    assert not gaps and len(wins) >= 25
    idx = np.array([w.index for w in wins])
    np.testing.assert_array_equal(idx, np.arange(len(wins)))
    t = np.array([w.t_s for w in wins])
    np.testing.assert_allclose(t, (idx * 1200 + 1200) / RATE_HZ, rtol=0, atol=1e-12)
    for w in wins:
        np.testing.assert_array_equal(w.frame, expected(src, range(6), w.index * 1200, 2400))
    cap_t = np.array([w.captured_monotonic_s for w in wins])
    assert np.all(np.diff(cap_t) >= 0)
    assert all(w.available_monotonic_s >= w.captured_monotonic_s for w in wins)
    # paced by the feeder: arrivals are on average one hop (25 ms) apart, within 2 ms
    # (individually 20 or 30 ms: every other window ends inside a 10 ms block). The
    # first windows may come in a burst (audio queued before the stream opened): skip them.
    late = cap_t[len(cap_t) // 3 :]
    assert abs((late[-1] - late[0]) / (len(late) - 1) - 0.025) < 0.002


def test_consumer_falling_behind_counts_overrun_and_resyncs(fake_arrays, rng):
    """A 0.3 s ring and a consumer that sleeps 0.8 s: audio is dropped, said so with an
    "overflow" gap of the right length, and later windows are still exact at their index."""
    src = make_signal(rng, 8, 3.0)
    with Feed(fake_arrays["aimtest_seeed8mic"], src):
        with ArrayCapture(placement("aimtest_seeed8mic"), ring_s=0.3) as cap:
            first, _ = collect(cap, 0.3, until=lambda w, g: len(w) >= 2)
            time.sleep(0.8)
            wins, gaps = collect(cap, 0.6)
            stats = cap.stats()
    assert len(first) >= 2
    overflow = [g for g in gaps if g.reason == "overflow"]
    assert len(overflow) >= 1
    assert stats.ring_overruns == len(overflow) and stats.lost_frames > 0
    # lost audio: the sleep minus what the ring still held (0.3 s ring) +- a window and blocks
    assert 0.8 - 0.3 - 0.1 <= overflow[0].lost_s <= 0.8 + 0.3  # + sleep overshoot on a loaded box
    assert stats.lost_frames == int(round(sum(g.lost_s for g in overflow) * RATE_HZ))
    after = [w for w in wins if w.t_s > overflow[0].t_s]
    assert after and after[0].after_gap
    # the index (and t_s) jumped by the lost windows; samples are still the recording's
    for w in after:
        np.testing.assert_array_equal(w.frame, expected(src, range(6), w.index * 2400, 2400))
        assert w.t_s == pytest.approx((w.index * 2400 + 1200) / RATE_HZ, abs=1e-12)


def test_portaudio_overflow_flag_makes_a_gap(fake_arrays, rng):
    """The callback counts PortAudio's input_overflow flag and the consumer reports it."""
    import sounddevice as sd

    src = make_signal(rng, 8, 2.0)
    with Feed(fake_arrays["aimtest_seeed8mic"], src) as feed:
        with ArrayCapture(placement("aimtest_seeed8mic"), stall_timeout_s=1.0) as cap:
            collect(cap, 0.3, until=lambda w, g: len(w) >= 2)
            feed.pause(0.4)
            time.sleep(0.1)  # the stream thread now waits in its read: no concurrent callback
            flags = sd.CallbackFlags(sd._lib.paInputOverflow)
            cap._stream._callback(np.zeros((BLOCK, 8), np.int16), BLOCK, None, flags)
            wins, gaps = collect(cap, 0.6, until=lambda w, g: bool(g))
            stats = cap.stats()
    assert [g.reason for g in gaps] == ["overflow"]
    assert "input overflow" in gaps[0].detail
    assert stats.input_overflows == 1 and stats.status_flags == 1


def test_stall_is_reported_and_capture_resumes(fake_arrays, rng):
    """The device stops delivering for 0.6 s: one "stall" gap within the timeout, then
    windows again (same stream: nothing lost, first window marked after_gap)."""
    src = make_signal(rng, 8, 3.0)
    with Feed(fake_arrays["aimtest_seeed8mic"], src) as feed:
        with ArrayCapture(placement("aimtest_seeed8mic"), stall_timeout_s=0.2, reopen_after_s=5.0) as cap:
            before, _ = collect(cap, 0.4)
            t_pause = time.monotonic()
            feed.pause(0.6)
            wins, gaps = collect(cap, 1.2)
            stats = cap.stats()
    assert [g.reason for g in gaps] == ["stall"]
    # reported after the timeout (less the block in flight) and, allowing for a loaded
    # 2-core CI box, well before the 0.6 s pause ends
    assert 0.15 <= gaps[0].monotonic_s - t_pause <= 0.55
    assert stats.stalls == 1 and stats.reopens == 0
    resumed = [w for w in wins if w.captured_monotonic_s > gaps[0].monotonic_s]
    assert len(resumed) >= 5 and resumed[0].after_gap
    for w in before + wins:
        np.testing.assert_array_equal(w.frame, expected(src, range(6), w.index * 2400, 2400))


def test_stalled_device_is_reopened_when_it_comes_back(fake_arrays, rng):
    """Silent for 1.5 s with reopen_after_s=0.3: the stream is closed (bounded, it is
    stuck in its read), reopened, and windows flow again after the device comes back."""
    src = make_signal(rng, 8, 4.0)
    with Feed(fake_arrays["aimtest_seeed8mic"], src) as feed:
        cap = ArrayCapture(placement("aimtest_seeed8mic"), stall_timeout_s=0.15, reopen_after_s=0.3,
                           retry_interval_s=0.2, close_timeout_s=0.2)
        with cap:
            collect(cap, 0.3)
            feed.pause(1.5)
            t_pause = time.monotonic()
            wins, gaps = collect(cap, 2.5, until=lambda w, g: sum(x.captured_monotonic_s > t_pause + 1.5 for x in w) >= 5)
            stats = cap.stats()
    reasons = [g.reason for g in gaps]
    assert reasons[0] == "stall" and "reopened" in reasons
    assert stats.reopens >= 1
    back = [w for w in wins if w.captured_monotonic_s > t_pause + 1.5]
    assert len(back) >= 5
    reopened = next(g for g in gaps if g.reason == "reopened")
    assert reopened.lost_s >= 0.3
    first_back = next(w for w in wins if w.t_s >= reopened.t_s)
    assert first_back.after_gap
    t = np.array([w.t_s for w in wins])
    assert np.all(np.diff(t) > 0)  # the capture clock never runs backwards across a reopen


def test_two_arrays_on_one_host(fake_arrays, rng):
    """Two 6-mic arrays captured at once, each exact, neither starved."""
    src1 = make_signal(rng, 8, 2.0)
    src2 = make_signal(rng, 8, 2.0)
    arrays = [placement("aimtest_seeed8mic", array_id="a1"), placement("aimtest2_seeed8mic", array_id="a2")]
    with Feed(fake_arrays["aimtest_seeed8mic"], src1), Feed(fake_arrays["aimtest2_seeed8mic"], src2):
        with SiteCapture(arrays) as site:
            wins, gaps = collect(site, 1.0)
            stats = site.stats()
    assert not gaps
    for aid, src in (("a1", src1), ("a2", src2)):
        mine = [w for w in wins if w.array_id == aid]
        assert len(mine) >= 15
        for w in mine:
            np.testing.assert_array_equal(w.frame, expected(src, range(6), w.index * 2400, 2400))
    assert {s.array_id for s in stats} == {"a1", "a2"}


def test_unplugged_device_is_found_again_after_a_rescan(fake_arrays, rng):
    """Unplug = the device vanishes from PortAudio's enumeration (config rewritten without
    it, then a rescan); the array reports a stall and retries; once the device is back the
    site's automatic rescan finds it and windows flow again."""
    import os
    from pathlib import Path

    from aim_mav.audio.alsa_fake import write_alsa_config
    from tests.live.harness import DEVICES

    root = Path(os.environ["XDG_CONFIG_HOME"])
    src = make_signal(rng, 8, 4.0)
    others = [d for d in DEVICES if d.name != "aimtest_seeed8mic"]
    try:
        with Feed(fake_arrays["aimtest_seeed8mic"], src, loop=True, max_queued_s=0.05):
            site = SiteCapture([placement("aimtest_seeed8mic")], rescan_after_s=0.4, stall_timeout_s=0.15,
                               retry_interval_s=0.1)
            with site:
                before, _ = collect(site, 0.3)
                write_alsa_config(root, others)          # unplug
                site.rescan("test: unplugged")
                t_unplug = time.monotonic()
                during, gaps = collect(site, 0.6)
                cap = site.capture("a1")
                assert "no input device named like 'aimtest_seeed8mic'" in cap.stats().last_error
                assert not [w for w in during if w.captured_monotonic_s > t_unplug]
                write_alsa_config(root, DEVICES)         # plug back in
                t_back = time.monotonic()
                after, gaps2 = collect(site, 3.0, until=lambda w, g: len(w) >= 5)
                stats = cap.stats()
    finally:
        write_alsa_config(root, DEVICES)
    assert len(before) >= 3
    assert [g.reason for g in gaps][:1] == ["stall"]
    assert "reopened" in [g.reason for g in gaps2]
    assert len(after) >= 5 and after[0].after_gap
    assert site.rescans >= 2 and stats.reopens >= 1
    # back within the rescan interval + a retry + a few windows
    assert after[0].captured_monotonic_s - t_back < 0.4 + 0.1 + 1.0


def test_close_from_another_thread_ends_iteration(fake_arrays, rng):
    """What a SIGINT/SIGTERM handler does: close() from elsewhere ends the consumer's
    loop promptly, and an ArrayCapture's iteration ends with a "closed" gap."""
    import threading

    src = make_signal(rng, 8, 3.0)
    with Feed(fake_arrays["aimtest_seeed8mic"], src), Feed(fake_arrays["aimtest_respeaker_usb"], src[:6]):
        site = SiteCapture([placement("aimtest_seeed8mic", array_id="a1"),
                            placement("aimtest_respeaker_usb", "respeaker_usb_v2", array_id="a2")]).start()
        threading.Timer(0.5, site.close).start()
        t0 = time.monotonic()
        n = sum(isinstance(item, CaptureWindow) for item in site)
        assert time.monotonic() - t0 < 1.2 and n >= 10
        cap = ArrayCapture(placement("aimtest_seeed8mic")).start()
        threading.Timer(0.3, cap.close).start()
        items = list(cap)
    assert isinstance(items[-1], CaptureGap) and items[-1].reason == "closed"
    assert all(isinstance(i, CaptureWindow) for i in items[:-1])
