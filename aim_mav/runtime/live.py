"""The live pipeline: capture -> front end -> tracker -> MAVLink bridge, on the capture clock.

One processing thread (the caller's) reads windows from :class:`aim_mav.audio.live.SiteCapture`
(whose PortAudio callbacks only copy into ring buffers), runs one
:class:`aim_mav.frontend.FrontEnd` per array, groups the arrays' windows of the same instant,
updates one :class:`aim_mav.tracking.Tracker` and publishes every estimate through
:class:`aim_mav.mavlink.Bridge` as soon as it exists.

Clock. The tracker runs on the first array's capture clock (samples since its capture began,
window centres, as a recording is stamped). Another array's windows are put on that clock
with the offset between the two capture clocks measured on the host's monotonic clock (the
smallest ``captured_monotonic_s - t_s`` seen, which filters the callback's jitter).

Latency. For each estimate: the time its MAVLink message left (``time.monotonic()`` after
``Bridge.publish``) minus the time the last sample of its newest window reached the audio
callback. With 50 ms windows and 10 ms PortAudio blocks the window length dominates; what
this module adds is front end + tracker + encoding.

Degradation. A :class:`~aim_mav.audio.live.CaptureGap` (overflow, stall, reopen) goes out as a
STATUSTEXT; no window means no tracker update and no estimate, so the bridge declares the
track lost after its ``lost_timeout_s`` and never repeats a stale pose. A device that comes
back is reopened by the capture layer and the track resumes (with a reset_counter step when
the bridge sees a jump).
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from aim_mav.config import DroneProfile, Site
from aim_mav.errors import AimError
from aim_mav.records import Estimate, Observation

__all__ = ["RunStats", "LiveRunner", "latency_histogram"]

IDENTIFY_S = 3.0   # audio buffered to identify the drone when the site names none
KEEP_SAMPLES = 72_000   # latency / processing samples kept (1 h at 20 Hz): memory stays flat on long runs


@dataclass
class RunStats:
    """What a live run did; latencies and processing times in seconds, per estimate / window
    (the newest ``KEEP_SAMPLES`` of each, so that a run of days keeps constant memory)."""

    windows: int = 0
    updates: int = 0
    estimates: int = 0
    sent: int = 0
    not_sent: dict[str, int] = field(default_factory=dict)
    gaps: dict[str, int] = field(default_factory=dict)
    latencies_s: deque[float] = field(default_factory=lambda: deque(maxlen=KEEP_SAMPLES))
    processing_s: deque[float] = field(default_factory=lambda: deque(maxlen=KEEP_SAMPLES))
    processing_cpu_s: deque[float] = field(default_factory=lambda: deque(maxlen=KEEP_SAMPLES))
    process_cpu_s: float = 0.0     # CPU time of the whole process (every thread) over the run
    wall_s: float = 0.0
    audio_s: float = 0.0
    drone: str = ""

    @property
    def headroom(self) -> float:
        """Audio seconds per second of processing (front end + tracker + bridge) of one window."""
        return self._headroom(self.processing_s)

    @property
    def cpu_headroom(self) -> float:
        """Audio seconds per CPU second of the processing thread for one window (its median):
        what :attr:`headroom` would be without the other threads' share of the cores and the GIL."""
        return self._headroom(self.processing_cpu_s)

    def _headroom(self, per_window_s: deque[float]) -> float:
        if not per_window_s or self.updates == 0:
            return float("nan")
        return (self.audio_s / self.updates) / max(float(np.median(per_window_s)), 1e-9)


def latency_histogram(latencies_s: Sequence[float], *, width: int = 40) -> list[str]:
    """Text histogram of latencies (ms) with median and p90, for ``--stats``."""
    if not latencies_s:
        return ["latency: no estimate was sent"]
    ms = np.asarray(latencies_s) * 1e3
    edges = [0, 1, 2, 5, 10, 20, 50, 100, 200, math.inf]
    counts, _ = np.histogram(ms, bins=edges)
    top = max(int(counts.max()), 1)
    lines = [f"latency, last sample captured -> message on the wire ({ms.size} estimates): "
             f"median {np.median(ms):.2f} ms, p90 {np.percentile(ms, 90):.2f} ms, max {ms.max():.1f} ms"]
    for lo, hi, c in zip(edges[:-1], edges[1:], counts):
        label = f"{lo:>4g}-{hi:<4g} ms" if math.isfinite(hi) else f"  >= {lo:g} ms  "
        lines.append(f"  {label} {'#' * int(round(width * c / top)):<{width}} {c}")
    return lines


class _Grouper:
    """Collects one window per array for each instant of the reference clock."""

    def __init__(self, array_ids: Sequence[str], hop_s: float) -> None:
        self.ids = list(array_ids)
        self.hop_s = hop_s
        self.offset_s: dict[str, float] = {}
        self.pending: dict[int, dict[str, tuple[Observation, float]]] = {}

    def clock_offset(self, array_id: str, t_s: float, captured_monotonic_s: float) -> float:
        off = captured_monotonic_s - t_s
        self.offset_s[array_id] = min(self.offset_s.get(array_id, off), off)
        return self.offset_s[array_id]

    def add(self, array_id: str, t_s: float, captured_monotonic_s: float,
            observation: Observation) -> list[tuple[float, list[Observation], float]]:
        """Add a window; return the instants now complete (t_s, observations, newest capture time)."""
        ref = self.ids[0]
        off = self.clock_offset(array_id, t_s, captured_monotonic_s)
        t_ref = t_s + off - self.offset_s.get(ref, off)
        k = int(round(t_ref / self.hop_s))
        self.pending.setdefault(k, {})[array_id] = (observation, captured_monotonic_s)
        ready = [b for b in self.pending if len(self.pending[b]) == len(self.ids) or b <= k - 2]
        out = []
        for b in sorted(ready):
            group = self.pending.pop(b)
            obs = [group[a][0] for a in self.ids if a in group]
            t = group[ref][0].t_s if ref in group else b * self.hop_s
            out.append((t, obs, max(v[1] for v in group.values())))
        return out


class LiveRunner:
    """Run the live pipeline for a site until stopped (or for ``duration_s`` of audio).

    ``scale`` multiplies every captured frame (full scale) before the front end, with
    ``units`` telling the front end what the product is: ``"full_scale"`` for real arrays,
    ``"pascal"`` when replaying a simulated recording whose scale is known.
    """

    def __init__(
        self,
        site: Site,
        *,
        outputs: Sequence,                        # aim_mav.mavlink.OutputSpec or connection strings
        drone: DroneProfile | None = None,
        mode: str = "aim",
        aids=None,                                # aim_mav.tracking.Aids (take-off point, route, altitude)
        flavor: str = "ardupilot",
        tlog: str | None = None,
        signing_key: bytes | None = None,
        sample_rate_hz: int = 48000,
        window_s: float = 0.05,
        units: str = "full_scale",
        scale: float = 1.0,
        capture_options: dict | None = None,
        on_estimate: Callable[[Estimate], None] | None = None,
        status: Callable[..., None] | None = None,
    ) -> None:
        self.site = site
        self.outputs = list(outputs)
        self.drone = drone
        self.mode = mode
        self.aids = aids
        self.flavor = flavor
        self.tlog = tlog
        self.signing_key = signing_key
        self.sample_rate_hz = sample_rate_hz
        self.window_s = window_s
        self.units = units
        self.scale = scale
        self.capture_options = dict(capture_options or {})
        self.on_estimate = on_estimate
        self.status = status
        self.stats = RunStats()
        self._stop = threading.Event()
        self._capture = None

    def stop(self) -> None:
        """Ask the run to end (safe from a signal handler or another thread)."""
        self._stop.set()
        if self._capture is not None:
            self._capture.close()

    # -- pieces ------------------------------------------------------------------------
    def _identify(self, buffered: list) -> DroneProfile:
        from aim_mav.config import load_drone
        from aim_mav.identify import Identifier, IdentityVote

        first = self.site.arrays[0].id
        mono = np.concatenate([w.frame[0] * self.scale for w in buffered if w.array_id == first])
        ident = Identifier.load()
        vote = IdentityVote()
        for answer in ident.identify_windows(mono, self.sample_rate_hz):
            result = vote.update(answer)
        if result.name == "unknown":
            raise AimError(f"{self.site.source or self.site.name}: the drone's sound matches no known profile in "
                           f"{IDENTIFY_S:g} s of audio; name it with --drone or 'drone:' in the site file")
        if self.status:
            self.status(f"identified the drone as {result.name} (confidence {result.confidence:.2f})")
        return load_drone(result.name)

    def run(self, *, duration_s: float | None = None, ready_timeout_s: float = 10.0) -> RunStats:
        from aim_mav.audio.live import CaptureGap, CaptureWindow, SiteCapture
        from aim_mav.blas import single_threaded_blas
        from aim_mav.frontend import FrontEnd
        from aim_mav.mavlink import Bridge, OutputSpec
        from aim_mav.tracking import Aids, Tracker

        single_threaded_blas()
        site, st = self.site, self.stats
        c = site.speed_of_sound_m_s
        hop_s = float(self.capture_options.get("hop_s", self.window_s))
        capture = SiteCapture(site, sample_rate_hz=self.sample_rate_hz, window_s=self.window_s, **self.capture_options)
        outputs = [o if isinstance(o, OutputSpec) else OutputSpec(o, role="autopilot") for o in self.outputs]
        t_wall0, cpu0 = time.monotonic(), time.process_time()
        with capture, Bridge(outputs, flavor=self.flavor, origin=site.origin, tlog=self.tlog,  # type: ignore[arg-type]
                             signing_key=self.signing_key) as bridge:
            self._capture = capture
            if self._stop.is_set():
                capture.close()
            if outputs and not bridge.wait_ready(ready_timeout_s) and self.status:
                self.status(f"no autopilot answered within {ready_timeout_s:g} s; estimates are held until one does")
            fronts: dict[str, FrontEnd] = {}
            tracker = None
            grouper = _Grouper([a.id for a in site.arrays], hop_s)
            buffered: list = []
            last_status = time.monotonic()
            t_last = 0.0

            def start_tracking(drone: DroneProfile) -> None:
                nonlocal tracker
                self.drone = drone
                st.drone = drone.name
                for a in site.arrays:
                    fronts[a.id] = FrontEnd(a.geometry, sample_rate_hz=self.sample_rate_hz, speed_of_sound_m_s=c,
                                            drone=drone, array_id=a.id, units=self.units)
                tracker = Tracker(list(site.arrays), drone, speed_of_sound_m_s=c, mode=self.mode,  # type: ignore[arg-type]
                                  aids=self.aids or Aids())

            if self.drone is not None:
                start_tracking(self.drone)

            def handle(win) -> None:
                nonlocal t_last
                t0, c0 = time.perf_counter(), time.thread_time()
                obs = fronts[win.array_id].process(win.t_s, win.frame * self.scale if self.scale != 1.0 else win.frame)
                for t_s, group, captured in grouper.add(win.array_id, win.t_s, win.captured_monotonic_s, obs):
                    est = tracker.update(t_s, group)  # type: ignore[union-attr]
                    st.updates += 1
                    t_last = max(t_last, t_s)
                    if est is None:
                        continue
                    st.estimates += 1
                    res = bridge.publish(est)
                    if res.sent:
                        st.sent += 1
                        st.latencies_s.append(time.monotonic() - captured)
                    else:
                        st.not_sent[res.reason] = st.not_sent.get(res.reason, 0) + 1
                    if self.on_estimate is not None:
                        self.on_estimate(est)
                st.processing_s.append(time.perf_counter() - t0)
                st.processing_cpu_s.append(time.thread_time() - c0)

            while not self._stop.is_set():
                item = capture.next(timeout_s=0.25)
                now = time.monotonic()
                if item is None:
                    pass
                elif isinstance(item, CaptureGap):
                    st.gaps[item.reason] = st.gaps.get(item.reason, 0) + 1
                    if item.reason != "closed":
                        bridge.statustext(f"aim-mav: {item.array_id} audio {item.reason}: {item.detail}"[:50])
                elif isinstance(item, CaptureWindow):
                    st.windows += 1
                    if tracker is None:
                        buffered.append(item)
                        if sum(w.array_id == site.arrays[0].id for w in buffered) * hop_s >= IDENTIFY_S:
                            start_tracking(self._identify(buffered))
                            for w in buffered:
                                handle(w)
                            buffered.clear()
                    else:
                        handle(item)
                    if duration_s is not None and item.t_s >= duration_s:
                        break
                if self.status and now - last_status >= 1.0:
                    last_status = now
                    self.status(self._status_line(bridge, capture, t_last), periodic=True)
            st.audio_s = t_last
            st.wall_s = time.monotonic() - t_wall0
            st.process_cpu_s = time.process_time() - cpu0
        self._capture = None
        return st

    def _status_line(self, bridge, capture, t_s: float) -> str:
        st = self.stats
        recent = [st.latencies_s[-i] for i in range(1, min(40, len(st.latencies_s)) + 1)]
        lat = np.median(recent) * 1e3 if recent else float("nan")
        overflows = sum(s.input_overflows + s.ring_overruns for s in capture.stats())
        tracks = bridge.status()
        state = "tracking" if st.sent else ("waiting" if st.estimates == 0 else "holding")
        return (f"t={t_s:7.1f} s  {state:<8}  sent {st.sent:6d}  latency {lat:5.1f} ms  "
                f"overflows {overflows}  gaps {sum(st.gaps.values())}  events {len(tracks.events)}")
