#!/usr/bin/env python3
"""Soak the live capture: a looped recording through PortAudio for N minutes.

A fake ALSA array (aim_mav.audio.alsa_fake: a ``file`` PCM over a FIFO) is fed a looped
multichannel recording at ``--speed`` x real time (1.0 = real time, as a real array);
:class:`aim_mav.audio.live.ArrayCapture` captures it through PortAudio exactly as it
would a ReSpeaker. Every window is checked sample for sample against the looped source.
Optionally (``--frontend``) every window also goes through the front end
(:class:`aim_mav.frontend.FrontEnd`) to measure the processing headroom.

Prints, every ``--report-s`` seconds and at the end: windows, dropped windows (index
jumps), gaps by reason, corrupted windows, overflows, RSS and its growth since the first
report, the capture latency (last sample reached the callback -> window handed over;
median / p95 / max) and, with ``--frontend``, the front end's time per window and the
headroom (hop / processing time). Exit status 1 if any window was dropped or corrupted
or RSS grew by 5 % or more (the issue's soak criteria).

    python tools/soak_live.py --minutes 30                # the issue's soak
    python tools/soak_live.py --minutes 3 --frontend      # a quick look, with the front end
    python tools/soak_live.py --manifest rec/manifest.yaml --array a1
"""

from __future__ import annotations

import argparse
import multiprocessing
import sys
import tempfile
import time
from collections import Counter

import numpy as np

from aim_mav.audio.alsa_fake import FakeArray, FifoFeeder, fake_alsa_arrays, to_int16_frames
from aim_mav.audio.live import ArrayCapture, CaptureGap, CaptureWindow
from aim_mav.config import ArrayPlacement, load_geometry

RATE_HZ = 48000
BLOCK = 480


def rss_mb() -> float:
    with open("/proc/self/status", encoding="ascii") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def synthetic(geometry, seconds: float, rng: np.random.Generator) -> np.ndarray:
    """A drone-like far-field source for the 6-mic array [shape=(8, n)] int16.

    BPF 180 Hz with 8 harmonics (-3 dB each) and 1 % rpm wander, plus broadband noise,
    arriving from azimuth 30 deg, elevation 20 deg (delays by FFT phase shift), plus
    independent microphone noise 30 dB down. Channels 6-7 (loop-back) are silent.
    """
    n = int(seconds * RATE_HZ)
    t = np.arange(n) / RATE_HZ
    f = 180.0 * (1 + 0.01 * np.sin(2 * np.pi * 0.3 * t))
    phase = 2 * np.pi * np.cumsum(f) / RATE_HZ
    s = sum(10 ** (-3 * k / 20) * np.sin((k + 1) * phase + k) for k in range(8))
    s = s + 0.3 * rng.standard_normal(n)
    az, el = np.radians(30.0), np.radians(20.0)
    u = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    tau = -(geometry.mics_m @ u) / 343.0  # arrival delay of each mic relative to the centre
    spec = np.fft.rfft(s)
    freqs = np.fft.rfftfreq(n, 1 / RATE_HZ)
    x = np.zeros((geometry.device_channels, n))
    for m, ch in enumerate(geometry.channels):
        x[ch] = np.fft.irfft(spec * np.exp(-2j * np.pi * freqs * tau[m]), n) + 0.03 * rng.standard_normal(n)
    x *= 0.25 / np.max(np.abs(x))
    return to_int16_frames(x).T.copy()  # int16, channels first


def from_manifest(path: str, array_id: str | None) -> tuple[np.ndarray, object]:
    from aim_mav.audio import open_recording

    rec = open_recording(path)
    arr = rec.manifest.arrays[0] if array_id is None else rec.manifest.array(array_id)
    if rec.manifest.sample_rate_hz != RATE_HZ:
        sys.exit(f"{path}: {rec.manifest.sample_rate_hz} Hz; the soak runs at {RATE_HZ} Hz")
    mics = rec.read_array(arr.id)
    geom = arr.placement.geometry
    x = np.zeros((geom.device_channels, mics.shape[1]))
    x[list(geom.channels)] = mics
    x *= 0.5 / max(np.max(np.abs(x)), 1e-12)   # device counts: -6 dBFS peak
    return to_int16_frames(x).T.copy(), arr.placement


def _feed_forever(fd: int, frames: np.ndarray, speed: float) -> None:
    """The fake device, in its own process (a real array does not share our GIL or CPU
    scheduling with the capture): loops the recording into the FIFO until terminated."""
    feeder = FifoFeeder(fd, frames, sample_rate_hz=RATE_HZ, chunk_frames=BLOCK, loop=True, speed=speed).start()
    feeder._thread.join()


class Samples:
    """Preallocated float64 store (a Python list of floats would itself grow RSS ~1 MB
    per 30 000 windows and be mistaken for a leak)."""

    def __init__(self, capacity: int) -> None:
        self.x = np.full(capacity, np.nan)
        self.n = 0
        self.mark = 0

    def add(self, v: float) -> None:
        if self.n < self.x.size:
            self.x[self.n] = v
            self.n += 1

    def interval(self) -> np.ndarray:
        out = self.x[self.mark : self.n]
        self.mark = self.n
        return out

    def all(self) -> np.ndarray:
        return self.x[: self.n]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--speed", type=float, default=1.0, help="feed at this multiple of real time (default 1)")
    ap.add_argument("--loop-s", type=float, default=20.0, help="length of the synthetic loop (s)")
    ap.add_argument("--manifest", help="loop this recording instead of the synthetic source")
    ap.add_argument("--array", help="array of --manifest (default: the first)")
    ap.add_argument("--frontend", action="store_true", help="run the front end on every window")
    ap.add_argument("--report-s", type=float, default=30.0)
    ap.add_argument("--seed", type=int, default=20261214)
    ap.add_argument("--feeder-thread", action="store_true",
                    help="feed the fake device from a thread of this process (default: its own process)")
    args = ap.parse_args(argv)

    rng = np.random.default_rng(args.seed)
    if args.manifest:
        src, base = from_manifest(args.manifest, args.array)
        geom = base.geometry
    else:
        geom = load_geometry("respeaker_6mic")
        src = synthetic(geom, args.loop_s, rng)
    n_loop = src.shape[1]
    mics = list(geom.channels)
    ref = src[mics].astype(np.float64) / 32768.0
    placement = ArrayPlacement(id="soak", geometry=geom, position_m=(0.0, 0.0, 1.0),
                               device="aimsoak_array", channels=geom.channels)

    frontend = None
    if args.frontend:
        from aim_mav.frontend import FrontEnd

        frontend = FrontEnd(geom, sample_rate_hz=RATE_HZ, speed_of_sound_m_s=343.0, array_id="soak")

    with tempfile.TemporaryDirectory(prefix="aim-soak-") as tmp, \
            fake_alsa_arrays(tmp, [FakeArray("aimsoak_array", geom.device_channels)]) as fds:
        frames = np.ascontiguousarray(src.T)
        if args.feeder_thread:
            feeder = FifoFeeder(fds["aimsoak_array"], frames, sample_rate_hz=RATE_HZ,
                                chunk_frames=BLOCK, loop=True, speed=args.speed).start()
        else:
            feeder = multiprocessing.get_context("fork").Process(
                target=_feed_forever, args=(fds["aimsoak_array"], frames, args.speed), daemon=True)
            feeder.start()
        cap = ArrayCapture(placement, sample_rate_hz=RATE_HZ, blocksize_frames=BLOCK,
                           stall_timeout_s=max(0.2, 0.2 / args.speed))
        hop = cap.n_hop
        n_win = cap.n_window
        print(f"soak: {args.minutes:g} min at {args.speed:g}x real time, {geom.name} on a fake ALSA device "
              f"({geom.device_channels} ch, {RATE_HZ} Hz, block {BLOCK}), loop {n_loop / RATE_HZ:.1f} s, "
              f"frontend {'on' if frontend else 'off'}", flush=True)
        print(f"{'t_s':>7} {'windows':>8} {'dropped':>7} {'corrupt':>7} {'gaps':>5} {'ovfl':>4} {'rss_MB':>7} "
              f"{'lat_med_ms':>10} {'lat_p95_ms':>10} {'lat_max_ms':>10} {'fe_med_ms':>9}", flush=True)
        t0 = time.monotonic()
        t_end = t0 + args.minutes * 60.0
        next_report = t0 + args.report_s
        last_index = -1
        dropped = corrupt = windows = 0
        gaps: Counter[str] = Counter()
        cap_windows = int(args.minutes * 60 * args.speed * RATE_HZ / hop * 1.1) + 100
        lat = Samples(cap_windows)
        fe_t = Samples(cap_windows if frontend is not None else 1)
        rss_first = None
        rss_last = rss_mb()
        cpu0 = time.process_time()
        with cap:
            while True:
                now = time.monotonic()
                if now >= t_end:
                    break
                item = cap.next(timeout_s=min(1.0, max(0.01, next_report - now)))
                if isinstance(item, CaptureWindow):
                    windows += 1
                    if item.index != last_index + 1:
                        dropped += item.index - last_index - 1
                    last_index = item.index
                    s0 = (item.index * hop) % n_loop
                    want = ref[:, s0 : s0 + n_win]
                    if want.shape[1] < n_win:
                        want = np.concatenate([want, ref[:, : n_win - want.shape[1]]], axis=1)
                    if not np.array_equal(item.frame, want):
                        corrupt += 1
                    lat.add(item.latency_s)
                    if frontend is not None:
                        t_fe = time.perf_counter()
                        frontend.process(item.t_s, item.frame)
                        fe_t.add(time.perf_counter() - t_fe)
                elif isinstance(item, CaptureGap):
                    gaps[item.reason] += 1
                    print(f"  gap at t_s={item.t_s:.3f}: {item.reason} {item.detail}", flush=True)
                if time.monotonic() >= next_report:
                    next_report += args.report_s
                    rss_last = rss_mb()
                    if rss_first is None:
                        rss_first = rss_last
                    _row(time.monotonic() - t0, windows, dropped, corrupt, gaps, cap, rss_last, lat.interval(),
                         fe_t.interval() if frontend is not None else None)
            stats = cap.stats()
        cpu = time.process_time() - cpu0
        wall = time.monotonic() - t0
        if args.feeder_thread:
            feeder.stop()
        else:
            feeder.terminate()
            feeder.join(2.0)
    rss_end = rss_mb()
    if rss_first is None:
        rss_first = rss_end
    growth = 100.0 * (rss_end - rss_first) / rss_first
    lat_ms = lat.all() * 1e3
    print()
    print(f"wall {wall:.1f} s, audio {windows * hop / RATE_HZ:.1f} s, windows {windows}, dropped {dropped}, "
          f"corrupt {corrupt}, gaps {dict(gaps) or 0}")
    print(f"callbacks {stats.callbacks}, input overflows {stats.input_overflows}, ring overruns "
          f"{stats.ring_overruns}, stalls {stats.stalls}, reopens {stats.reopens}")
    print(f"RSS first report {rss_first:.1f} MB -> end {rss_end:.1f} MB: growth {growth:+.2f} % (limit < 5 %)")
    if lat_ms.size:
        print(f"capture latency (last sample in callback -> window available): median {np.median(lat_ms):.3f} ms, "
              f"p95 {np.percentile(lat_ms, 95):.3f} ms, max {lat_ms.max():.3f} ms over {lat_ms.size} windows")
    where = "feeder included" if args.feeder_thread else "feeder process not included"
    print(f"process CPU {cpu:.1f} s over {wall:.1f} s wall ({100 * cpu / wall:.1f} % of one core, {where})")
    if fe_t.n and frontend is not None:
        fe = fe_t.all()
        hop_s = hop / RATE_HZ
        print(f"front end: median {np.median(fe) * 1e3:.2f} ms per {hop_s * 1e3:.0f} ms window -> headroom "
              f"{hop_s / np.median(fe):.1f}x real time (p95 {np.percentile(fe, 95) * 1e3:.2f} ms)")
    ok = dropped == 0 and corrupt == 0 and growth < 5.0 and not gaps
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


def _row(t, windows, dropped, corrupt, gaps, cap, rss, lat_int, fe_int) -> None:
    lat = lat_int * 1e3 if lat_int.size else np.array([np.nan])
    fe = f"{np.median(fe_int) * 1e3:9.2f}" if fe_int is not None and fe_int.size else f"{'-':>9}"
    st = cap.stats()
    print(f"{t:7.0f} {windows:8d} {dropped:7d} {corrupt:7d} {sum(gaps.values()):5d} {st.input_overflows:4d} "
          f"{rss:7.1f} {np.median(lat):10.3f} {np.percentile(lat, 95):10.3f} {np.max(lat):10.3f} {fe}", flush=True)


if __name__ == "__main__":
    sys.exit(main())
