"""Live capture from microphone arrays through PortAudio, as 50 ms windows on the capture clock.

One :class:`ArrayCapture` per array (a ``sounddevice.InputStream``), several per host
(:class:`SiteCapture`). The audio callback only copies the block into a preallocated
:class:`~aim_mav.audio.ring.CaptureRing` (channels first; the one transpose), counts
PortAudio's status flags and wakes the consumer; everything else runs in the consumer's
thread, in :meth:`ArrayCapture.poll` / :meth:`ArrayCapture.next`:

* windows ``frame`` [shape=(n_mics, n_window)] (float64, device full scale = 1.0, mics in
  geometry order through the site file's channel map) every ``hop_s``, stamped
  ``t_s = (start + n_window / 2) / fs`` on the capture clock (samples since the capture
  began: the window *centre*, as :func:`aim_mav.frontend.frames.iter_frames` stamps a
  recording), with ``captured_monotonic_s`` = ``time.monotonic()`` when the block holding
  the window's last sample reached the callback, and ``available_monotonic_s`` when the
  window was handed over; their difference is the capture layer's latency;
* :class:`CaptureGap` records when audio is missing, so the tracker can coast and the
  bridge stop sending: ``"overflow"`` (PortAudio reported an input overflow, or the
  consumer fell more than the ring behind and samples were lost), ``"stall"`` (no audio for
  ``stall_timeout_s``: a device unplugged or hung), ``"reopened"`` (the stream was opened
  again after a stall; the capture clock jumps by the wall-clock time lost), and
  ``"closed"`` (the source was closed);
* a device that stops delivering is closed after ``reopen_after_s`` (or at once if the
  stream reports that it ended) and opened again every ``retry_interval_s`` until it is
  back. Closing is bounded (``close_timeout_s``, in a helper thread): a driver stuck inside
  a read must not hang the runtime.

PortAudio enumerates devices once; a USB array re-plugged under another card number is
only seen after a re-initialisation. :class:`SiteCapture` does that (:meth:`SiteCapture.rescan`,
closing and reopening every array) when an array has been without a stream for
``rescan_after_s``, unless a stream is stuck in its driver.

Capture clock across a reopen: the lost wall-clock time is added to the sample count, so
``t_s`` keeps running at the pace of the host clock; between reopens it is the device's
own sample clock (which drifts against other arrays' by their crystals' ppm; use
``captured_monotonic_s`` to line arrays up on the host clock).

Latency: a window is ready when the block holding its last sample arrives, so choose
``blocksize_frames`` dividing ``hop_s`` (480 = 10 ms divides 50 ms and 25 ms); otherwise a
window waits up to one more block. PortAudio's own input latency estimate for the open
stream is :attr:`CaptureStats.input_latency_s`.

Typical use (the runtime's processing thread)::

    with SiteCapture(load_site("lab.yaml")) as capture:     # DeviceError/AudioFormatError: exit 2
        for item in capture:                                 # until capture.close()
            if isinstance(item, CaptureWindow):
                observation = frontends[item.array_id].process(item.t_s, item.frame)
            else:                                            # CaptureGap: coast, maybe STATUSTEXT
                tracker_coasts(item.array_id, item.reason, item.detail)
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from aim_mav.audio.devices import DeviceError, InputDevice, check_capture, import_sounddevice, resolve_device
from aim_mav.audio.ring import CaptureRing
from aim_mav.config import ArrayPlacement, Site
from aim_mav.errors import AudioFormatError

__all__ = [
    "ArrayCapture",
    "SiteCapture",
    "CaptureWindow",
    "CaptureGap",
    "CaptureStats",
    "CaptureItem",
    "GapReason",
    "open_site_capture",
]

GapReason = Literal["overflow", "stall", "reopened", "closed"]
SampleType = Literal["int16", "int32", "float32"]
_FULL_SCALE = {"int16": 32768.0, "int32": 2147483648.0, "float32": 1.0}


@dataclass(frozen=True, eq=False)
class CaptureWindow:
    """One window of one array.

    ``frame`` [shape=(n_mics, n_window)] float32 full scale, mics in geometry order (what
    the front end computes in; int16 and int32 samples scale exactly enough: 24 bits).
    ``t_s`` is the window centre on the capture clock; ``index`` counts windows of this
    array (a gap shows as a jump). ``after_gap`` marks the first window after a
    :class:`CaptureGap` (its ``t_s`` is not one hop after the previous window's).
    """

    array_id: str
    index: int
    t_s: float
    frame: np.ndarray
    captured_monotonic_s: float
    available_monotonic_s: float
    after_gap: bool = False

    @property
    def latency_s(self) -> float:
        """Last sample reached the callback -> window handed over (capture layer only)."""
        return self.available_monotonic_s - self.captured_monotonic_s


@dataclass(frozen=True)
class CaptureGap:
    """Audio of ``array_id`` is missing from ``t_s`` on (capture clock), for ``reason``.

    ``lost_s`` is how much audio was lost when known (overflow, reopen), else NaN (a stall
    in progress: the length is known only when audio comes back). ``detail`` is a line for
    a STATUSTEXT or a log.
    """

    array_id: str
    t_s: float
    reason: GapReason
    monotonic_s: float
    lost_s: float = float("nan")
    detail: str = ""


CaptureItem = CaptureWindow | CaptureGap


@dataclass(frozen=True)
class CaptureStats:
    """Counters of one array's capture since it was opened (a snapshot)."""

    array_id: str
    device: str
    windows: int
    input_overflows: int       # PortAudio status flag input_overflow, in callbacks
    status_flags: int          # callbacks with any status flag set
    ring_overruns: int         # times the consumer fell more than the ring behind
    lost_frames: int           # frames dropped by overflows/overruns (not stalls)
    stalls: int
    reopens: int
    callbacks: int
    input_latency_s: float = float("nan")  # PortAudio's estimate for the open stream
    last_error: str = ""


class _Stream:
    """One opened PortAudio stream and the ring its callback fills (one per (re)open).

    A new object per open, so a stream abandoned while stuck can never write into the
    ring of its successor.
    """

    def __init__(self, sd: Any, device: InputDevice, *, n_channels: int, sample_rate_hz: int, dtype: str,
                 blocksize_frames: int, latency: str | float, ring_frames: int, wake: threading.Event) -> None:
        self.ring = CaptureRing(n_channels, ring_frames, dtype=dtype)
        self.wake = wake
        self.input_overflows = 0
        self.status_flags = 0
        self.callbacks = 0
        self.finished = False
        self.opened_monotonic_s = time.monotonic()
        self.stream = sd.InputStream(
            device=device.index,
            channels=n_channels,
            samplerate=sample_rate_hz,
            dtype=dtype,
            blocksize=blocksize_frames,
            latency=latency,
            callback=self._callback,
            finished_callback=self._finished,
        )

    def _callback(self, indata: np.ndarray, frames: int, time_info: Any, status: Any) -> None:
        # Real-time path: copy, count, wake. Nothing else (CONVENTIONS.md, "Real time").
        now = time.monotonic()
        if status:
            self.status_flags += 1
            if status.input_overflow:
                self.input_overflows += 1
        self.ring.write(indata, now)
        self.callbacks += 1
        self.wake.set()

    def _finished(self) -> None:
        self.finished = True
        self.wake.set()

    def start(self) -> None:
        self.stream.start()

    def close(self, timeout_s: float) -> bool:
        """Abort and close, waiting at most ``timeout_s``; True if it closed in time."""
        def _do() -> None:
            try:
                self.stream.abort(ignore_errors=True)
                self.stream.close(ignore_errors=True)
            except Exception:  # noqa: BLE001 - a dying device may fail in any way; we move on
                pass

        t = threading.Thread(target=_do, name="aim-capture-close", daemon=True)
        self._closer = t
        t.start()
        t.join(timeout_s)
        return not t.is_alive()

    @property
    def stuck(self) -> bool:
        """True while a close is still waiting for the driver (its thread is in a read)."""
        t = getattr(self, "_closer", None)
        return t is not None and t.is_alive()


class ArrayCapture:
    """Capture one array of a site: windows of ``window_s`` every ``hop_s``.

    ``ArrayCapture(placement, sample_rate_hz=48000)`` resolves ``placement.device`` (a
    name fragment or index; ``None``: the one connected device recognised as the
    placement's geometry), checks with PortAudio that it captures the channels the
    geometry needs at the rate, and raises :class:`~aim_mav.audio.devices.DeviceError`
    or :class:`~aim_mav.errors.AudioFormatError` if not. Nothing is opened until
    :meth:`start` (or ``with``).

    ``blocksize_frames`` is the PortAudio block (10 ms by default; smaller blocks cut
    latency, larger ones save CPU); ``ring_s`` how far the consumer may fall behind before
    audio is lost; ``dtype`` the sample type asked of the device (``int16`` is what the
    ReSpeaker codecs deliver). ``latency`` is PortAudio's suggested input latency:
    ``"low"`` keeps the driver's period at one block, so a window is ready as soon as its
    last block arrives; a larger value (e.g. ``0.1``) gives the driver more buffer against
    overflows on a loaded host, but PortAudio then reads in larger periods (windows come
    in bursts, up to a period late). The fake ALSA devices of
    :mod:`aim_mav.audio.alsa_fake` need ``"low"``.
    """

    def __init__(
        self,
        placement: ArrayPlacement,
        *,
        sample_rate_hz: int = 48000,
        window_s: float = 0.05,
        hop_s: float = 0.05,
        blocksize_frames: int = 480,
        ring_s: float = 2.0,
        stall_timeout_s: float = 0.2,
        reopen_after_s: float = 1.0,
        retry_interval_s: float = 0.5,
        close_timeout_s: float = 0.5,
        dtype: SampleType = "int16",
        latency: str | float = "low",
        wake: threading.Event | None = None,
    ) -> None:
        self.placement = placement
        self.array_id = placement.id
        what = f"array {placement.id}"
        if not (isinstance(sample_rate_hz, int) and 8000 <= sample_rate_hz <= 384000):
            raise AudioFormatError(f"{what}: sample_rate_hz={sample_rate_hz!r} must be an integer in 8000..384000")
        if dtype not in _FULL_SCALE:
            raise AudioFormatError(f"{what}: dtype={dtype!r} must be one of {', '.join(_FULL_SCALE)}")
        self.sample_rate_hz = sample_rate_hz
        self.n_window = _frames(window_s, sample_rate_hz, "window_s", what)
        self.n_hop = _frames(hop_s, sample_rate_hz, "hop_s", what)
        if blocksize_frames < 16:
            raise AudioFormatError(f"{what}: blocksize_frames={blocksize_frames} must be at least 16")
        self.blocksize_frames = int(blocksize_frames)
        ring_frames = int(round(ring_s * sample_rate_hz))
        if ring_frames < 2 * (self.n_window + self.blocksize_frames):
            raise AudioFormatError(
                f"{what}: ring_s={ring_s:g} s is too short for {self.n_window}-sample windows and "
                f"{self.blocksize_frames}-sample blocks (at least {2 * (self.n_window + self.blocksize_frames) / sample_rate_hz:.3f} s)"
            )
        for name, v in (("stall_timeout_s", stall_timeout_s), ("reopen_after_s", reopen_after_s),
                        ("retry_interval_s", retry_interval_s), ("close_timeout_s", close_timeout_s)):
            if not (np.isfinite(v) and v > 0):
                raise AudioFormatError(f"{what}: {name}={v!r} must be a positive number of seconds")
        self.ring_frames = ring_frames
        self.stall_timeout_s = float(stall_timeout_s)
        self.reopen_after_s = max(float(reopen_after_s), float(stall_timeout_s))
        self.retry_interval_s = float(retry_interval_s)
        self.close_timeout_s = float(close_timeout_s)
        self.dtype = dtype
        self.latency = latency
        self._scale = 1.0 / _FULL_SCALE[dtype]
        self._wake = wake if wake is not None else threading.Event()

        self._sd = import_sounddevice()
        self.device = resolve_device(placement.device, geometry=placement.geometry.name, what=what)
        self.mic_channels = tuple(int(c) for c in placement.channels)
        need = max(self.mic_channels) + 1
        geom_ch = placement.geometry.device_channels
        # Open all the channels the geometry says the device has when it offers them,
        # else just enough for the mapped microphones.
        self.n_open = geom_ch if self.device.max_input_channels >= geom_ch >= need else need
        check_capture(self.device, channels=self.n_open, sample_rate_hz=sample_rate_hz, dtype=dtype, what=what)
        self._chan_idx = list(self.mic_channels)

        self._stream: _Stream | None = None
        self._lock = threading.RLock()  # consumer vs. close()/suspend() from other threads
        self._abandoned: list[_Stream] = []
        self._closed = False
        self._started = False
        # consumer state
        self._next_start = 0            # absolute frame of the next window in this stream
        self._clock_offset = 0          # capture-clock frames before this stream began
        self._rec_hint = 0
        self._index = 0
        self._pending: list[CaptureItem] = []
        self._after_gap = False
        self._stalled_since: float | None = None
        self._next_retry_s = 0.0
        self._seen_overflows = 0
        # counters
        self._windows = 0
        self._ring_overruns = 0
        self._lost_frames = 0
        self._stalls = 0
        self._reopens = 0
        self._overflows_total = 0
        self._flags_total = 0
        self._callbacks_total = 0
        self._last_error = ""

    # -- lifecycle -----------------------------------------------------------------------
    def start(self) -> ArrayCapture:
        """Open and start the stream; a device that cannot be opened is a DeviceError."""
        if self._closed:
            raise DeviceError(f"array {self.array_id}: capture already closed")
        if self._started:
            return self
        try:
            self._stream = self._open()
        except self._sd.PortAudioError as err:
            raise DeviceError(f"array {self.array_id}: cannot open '{self.device.name}': {err}") from err
        self._started = True
        return self

    def _open(self) -> _Stream:
        s = _Stream(self._sd, self.device, n_channels=self.n_open, sample_rate_hz=self.sample_rate_hz,
                    dtype=self.dtype, blocksize_frames=self.blocksize_frames, latency=self.latency,
                    ring_frames=self.ring_frames, wake=self._wake)
        try:
            s.start()
        except Exception:
            s.close(self.close_timeout_s)
            raise
        return s

    def close(self) -> None:
        """Stop capturing (bounded wait); idempotent; safe from another thread or a
        signal handler's thread (it waits for a :meth:`poll` in progress)."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            if self._stream is not None:
                self._fold_counters(self._stream)
                if not self._stream.close(self.close_timeout_s):
                    self._abandoned.append(self._stream)
                self._stream = None
        self._wake.set()

    def __enter__(self) -> ArrayCapture:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def running(self) -> bool:
        """True while a stream is open and delivering (not stalled)."""
        return self._stream is not None and self._stalled_since is None

    @property
    def wake(self) -> threading.Event:
        """Set by the callback whenever audio arrives (shared by a :class:`SiteCapture`)."""
        return self._wake

    # -- consumer ------------------------------------------------------------------------
    def poll(self) -> CaptureItem | None:
        """The next window or gap if one is ready now, else None. Never blocks long.

        Call from one consumer thread only.
        """
        with self._lock:
            return self._poll()

    def _poll(self) -> CaptureItem | None:
        if self._pending:
            return self._pending.pop(0)
        if self._closed or not self._started:
            return None
        s = self._stream
        now = time.monotonic()
        if s is None:  # stalled and closed: try to reopen
            self._try_reopen(now)
            return self._pending.pop(0) if self._pending else None
        ring = s.ring
        # PortAudio's own overflow flag: audio was lost in the driver.
        if s.input_overflows != self._seen_overflows:
            self._seen_overflows = s.input_overflows
            self._after_gap = True
            self._pending.append(self._gap("overflow", now, detail=f"input overflow reported by PortAudio ({s.input_overflows} so far)"))
            return self._pending.pop(0)
        written = ring.written
        if written >= self._next_start + self.n_window:
            if self._stalled_since is not None:  # audio is back on the same stream
                self._stalled_since = None
                self._after_gap = True
            return self._take_window(s, now)
        # no whole window: stalled?
        last = ring.last_arrival_s if ring.n_blocks else s.opened_monotonic_s
        quiet_s = now - last
        if s.finished or quiet_s > self.stall_timeout_s:
            if self._stalled_since is None:
                self._stalled_since = last
                self._stalls += 1
                why = "the stream ended" if s.finished else f"no audio for {quiet_s * 1e3:.0f} ms"
                self._last_error = f"'{self.device.name}': {why}"
                return self._gap("stall", now, detail=f"array {self.array_id}: {why} on '{self.device.name}'")
            if s.finished or now - self._stalled_since > self.reopen_after_s:
                self._drop_stream()
                self._try_reopen(now)
                return self._pending.pop(0) if self._pending else None
        return None

    def next(self, timeout_s: float | None = None) -> CaptureItem | None:
        """Wait for the next window or gap; None after ``timeout_s`` or once closed."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while True:
            self._wake.clear()
            item = self.poll()
            if item is not None or self._closed:
                return item
            wait = min(self.stall_timeout_s / 4, self.retry_interval_s)
            if deadline is not None:
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                wait = min(wait, left)
            self._wake.wait(wait)

    def __iter__(self) -> Iterator[CaptureItem]:
        """Windows and gaps until :meth:`close` (from another thread, or a signal)."""
        while not self._closed:
            item = self.next(timeout_s=0.5)
            if item is not None:
                yield item
        yield CaptureGap(self.array_id, self._t_now(), "closed", time.monotonic(), detail="capture closed")

    def stats(self) -> CaptureStats:
        s = self._stream
        return CaptureStats(
            array_id=self.array_id,
            device=self.device.name,
            windows=self._windows,
            input_overflows=self._overflows_total + (s.input_overflows if s else 0),
            status_flags=self._flags_total + (s.status_flags if s else 0),
            ring_overruns=self._ring_overruns,
            lost_frames=self._lost_frames,
            stalls=self._stalls,
            reopens=self._reopens,
            callbacks=self._callbacks_total + (s.callbacks if s else 0),
            input_latency_s=float(s.stream.latency) if s else float("nan"),
            last_error=self._last_error,
        )

    def suspend(self, why: str) -> bool:
        """Close the stream now (bounded) and treat the array as stalled; :meth:`poll`
        reopens it. Used around a PortAudio rescan. False if the close timed out."""
        with self._lock:
            return self._suspend(why)

    def _suspend(self, why: str) -> bool:
        if self._closed or self._stream is None:
            return True
        now = time.monotonic()
        s = self._stream
        if self._stalled_since is None:
            self._stalled_since = s.ring.last_arrival_s if s.ring.n_blocks else now
            self._stalls += 1
            self._pending.append(self._gap("stall", now, detail=f"array {self.array_id}: {why}"))
        self._drop_stream()
        self._next_retry_s = 0.0
        return not s.stuck

    def outage_s(self, now: float | None = None) -> float:
        """How long the array has had no open stream (0 while it has one)."""
        if self._stream is not None or self._stalled_since is None or self._closed:
            return 0.0
        return (time.monotonic() if now is None else now) - self._stalled_since

    @property
    def stuck_streams(self) -> int:
        """Streams abandoned while their close waits on the driver (no rescan while > 0)."""
        self._abandoned = [a for a in self._abandoned if a.stuck]
        return len(self._abandoned)

    def retry_now(self) -> None:
        self._next_retry_s = 0.0

    # -- internals -----------------------------------------------------------------------
    def _take_window(self, s: _Stream, now: float) -> CaptureItem:
        ring = s.ring
        start = self._next_start
        if start < ring.oldest_safe():
            return self._overrun(s, now)
        frame = ring.read(start, self.n_window, self._chan_idx)
        if frame is None:
            return self._overrun(s, now)
        captured, self._rec_hint = ring.arrival_of(start + self.n_window, self._rec_hint)
        self._next_start = start + self.n_hop
        t_s = (self._clock_offset + start + 0.5 * self.n_window) / self.sample_rate_hz
        out = frame.astype(np.float32)
        out *= np.float32(self._scale)
        w = CaptureWindow(self.array_id, self._index, t_s, out, captured, time.monotonic(), self._after_gap)
        self._after_gap = False
        self._index += 1
        self._windows += 1
        return w

    def _overrun(self, s: _Stream, now: float) -> CaptureGap:
        """The consumer fell behind the ring: skip, on the hop grid, to the newest whole
        window, and say how much audio was dropped."""
        newest = s.ring.written - self.n_window
        skip_hops = max(1, (newest - self._next_start) // self.n_hop)
        lost = skip_hops * self.n_hop
        gap = self._gap("overflow", now, lost_s=lost / self.sample_rate_hz,
                        detail=f"array {self.array_id}: consumer fell {lost / self.sample_rate_hz * 1e3:.0f} ms behind; audio dropped")
        self._ring_overruns += 1
        self._lost_frames += lost
        self._index += skip_hops
        self._next_start += lost
        self._after_gap = True
        return gap

    def _drop_stream(self) -> None:
        s = self._stream
        if s is None:
            return
        self._fold_counters(s)
        self._stream = None
        if not s.close(self.close_timeout_s):
            self._abandoned.append(s)   # stuck in the driver; it cannot touch the next ring

    def _fold_counters(self, s: _Stream) -> None:
        self._overflows_total += s.input_overflows
        self._flags_total += s.status_flags
        self._callbacks_total += s.callbacks
        # capture clock: frames of this stream, rounded to whole hops past the last window
        self._clock_offset += self._next_start
        self._next_start = 0
        self._rec_hint = 0
        self._seen_overflows = 0

    def _try_reopen(self, now: float) -> None:
        if now < self._next_retry_s:
            return
        self._next_retry_s = now + self.retry_interval_s
        try:
            self.device = resolve_device(self.placement.device, geometry=self.placement.geometry.name,
                                         what=f"array {self.array_id}")
            check_capture(self.device, channels=self.n_open, sample_rate_hz=self.sample_rate_hz, dtype=self.dtype,
                          what=f"array {self.array_id}")
            s = self._open()
        except Exception as err:  # noqa: BLE001 - any failure means "not back yet"
            self._last_error = f"reopen failed: {err}"
            return
        t_open = time.monotonic()
        stalled_since = self._stalled_since if self._stalled_since is not None else t_open
        lost_frames = int(round((t_open - stalled_since) * self.sample_rate_hz))
        hops = -(-lost_frames // self.n_hop)
        t_gap = self._t_now()
        self._clock_offset += hops * self.n_hop
        self._index += hops
        self._stream = s
        self._reopens += 1
        self._stalled_since = None
        self._after_gap = True
        self._pending.append(CaptureGap(self.array_id, t_gap, "reopened", t_open, lost_s=hops * self.n_hop / self.sample_rate_hz,
                                        detail=f"array {self.array_id}: '{self.device.name}' reopened"))

    def _gap(self, reason: GapReason, now: float, *, lost_s: float = float("nan"), detail: str = "") -> CaptureGap:
        return CaptureGap(self.array_id, self._t_now(), reason, now, lost_s, detail)

    def _t_now(self) -> float:
        """Capture-clock time of the next window's centre."""
        return (self._clock_offset + self._next_start + 0.5 * self.n_window) / self.sample_rate_hz


def _frames(seconds: float, rate: int, name: str, what: str) -> int:
    if not (isinstance(seconds, (int, float)) and np.isfinite(seconds) and seconds > 0):
        raise AudioFormatError(f"{what}: {name}={seconds!r} must be a positive number of seconds")
    n = int(round(seconds * rate))
    if n < 16:
        raise AudioFormatError(f"{what}: {name}={seconds:g} s is only {n} samples at {rate} Hz; at least 16 needed")
    return n


class SiteCapture:
    """All arrays of a site, captured at once; one consumer reads whichever is ready.

    ``SiteCapture(site, sample_rate_hz=48000, **array_options)`` resolves and checks every
    array's device first (all errors before anything opens), then :meth:`start` opens
    them. :meth:`next` returns the next :class:`CaptureWindow` or :class:`CaptureGap` of
    any array (round robin over ready arrays, so one busy array cannot starve another).
    """

    def __init__(self, site: Site | Sequence[ArrayPlacement], *, sample_rate_hz: int = 48000,
                 rescan_after_s: float | None = 3.0, **options: Any) -> None:
        placements = tuple(site.arrays) if isinstance(site, Site) else tuple(site)
        if not placements:
            raise DeviceError("no arrays to capture")
        self._wake = threading.Event()
        self.captures: tuple[ArrayCapture, ...] = tuple(
            ArrayCapture(p, sample_rate_hz=sample_rate_hz, wake=self._wake, **options) for p in placements
        )
        seen: dict[int, str] = {}
        for c in self.captures:
            if c.device.index in seen:
                raise DeviceError(
                    f"arrays {seen[c.device.index]} and {c.array_id} both name device '{c.device.name}'"
                )
            seen[c.device.index] = c.array_id
        self._rr = 0
        self._closed = False
        self.rescan_after_s = rescan_after_s
        self._last_rescan_s = time.monotonic()
        self.rescans = 0

    def start(self) -> SiteCapture:
        started = []
        try:
            for c in self.captures:
                c.start()
                started.append(c)
        except Exception:
            for c in started:
                c.close()
            raise
        return self

    def close(self) -> None:
        self._closed = True
        for c in self.captures:
            c.close()
        self._wake.set()

    def __enter__(self) -> SiteCapture:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def capture(self, array_id: str) -> ArrayCapture:
        for c in self.captures:
            if c.array_id == array_id:
                return c
        raise KeyError(array_id)

    def rescan(self, why: str = "device list rescanned") -> None:
        """Re-enumerate PortAudio's devices (a re-plugged USB array may come back under
        another card number) and reopen every array. All streams are closed first, so
        every array reports a gap. DeviceError if a stream is stuck in its driver
        (PortAudio's terminate would hang on it); try again later."""
        from aim_mav.audio.devices import rescan as _rescan

        self._last_rescan_s = time.monotonic()
        for c in self.captures:
            c.suspend(why)
        stuck = [c.array_id for c in self.captures if c.stuck_streams]
        if stuck:
            raise DeviceError(f"cannot rescan devices: a stream of {', '.join(stuck)} is stuck in its driver")
        _rescan()
        self.rescans += 1
        for c in self.captures:
            c.retry_now()

    def _maybe_rescan(self) -> None:
        if self.rescan_after_s is None:
            return
        now = time.monotonic()
        if now - self._last_rescan_s < self.rescan_after_s:
            return
        if any(c.outage_s(now) > self.rescan_after_s for c in self.captures):
            try:
                self.rescan("device missing: rescanning devices")
            except DeviceError:
                pass

    def poll(self) -> CaptureItem | None:
        self._maybe_rescan()
        n = len(self.captures)
        for k in range(n):
            c = self.captures[(self._rr + k) % n]
            item = c.poll()
            if item is not None:
                self._rr = (self._rr + k + 1) % n
                return item
        return None

    def next(self, timeout_s: float | None = None) -> CaptureItem | None:
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        tick = min(min(c.stall_timeout_s for c in self.captures) / 4, 0.05)
        while not self._closed:
            self._wake.clear()
            item = self.poll()
            if item is not None:
                return item
            wait = tick
            if deadline is not None:
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                wait = min(wait, left)
            self._wake.wait(wait)
        return None

    def __iter__(self) -> Iterator[CaptureItem]:
        while not self._closed:
            item = self.next(timeout_s=0.5)
            if item is not None:
                yield item

    def stats(self) -> tuple[CaptureStats, ...]:
        return tuple(c.stats() for c in self.captures)


def open_site_capture(site: Site, *, sample_rate_hz: int = 48000, **options: Any) -> SiteCapture:
    """Check every array's device and start capturing them all (see :class:`SiteCapture`)."""
    return SiteCapture(site, sample_rate_hz=sample_rate_hz, **options).start()
