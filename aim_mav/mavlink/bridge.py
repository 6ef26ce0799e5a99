"""The MAVLink bridge: estimates in, external navigation + QGroundControl markers + tlog out.

::

    with Bridge(["tcp:127.0.0.1:5760", OutputSpec("udpout:127.0.0.1:14550", role="gcs")],
                flavor="ardupilot", origin=site.origin, tlog="flight.tlog") as bridge:
        bridge.wait_ready(timeout_s=5.0)
        for estimate in tracker:
            bridge.publish(estimate)

What it does (DESIGN.md, "MAVLink bridge"; each rule is tested in tests/mavlink):

* MAVLink 2 only, optional MAVLink 2 signing (:func:`load_signing_key`); with signing on,
  unsigned incoming messages are ignored (and counted).
* HEARTBEAT as MAV_TYPE_ONBOARD_CONTROLLER from MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY at
  ``heartbeat_hz`` (>= 1 Hz) on every output.
* SET_GPS_GLOBAL_ORIGIN + SET_HOME_POSITION to the autopilot's system id, repeated every
  ``origin_retry_s`` until it reports GPS_GLOBAL_ORIGIN; again after a reboot or link loss.
  With an origin configured, no position is sent before the origin is acknowledged
  (``wait_for_origin``).
* One clock (:class:`~aim_mav.mavlink.clock.LinkClock`) for every ``time_usec`` and for
  TIMESYNC (ns): requests answered, and initiated every ``timesync_interval_s``.
* Rate control: an estimate is sent only if >= 1/``max_rate_hz`` (20..50 Hz, so >= 20 ms;
  default 45 Hz = 22 ms) passed on that clock since the last one sent; faster input is
  decimated, and a 30 Hz tracker with up to 11 ms of jitter passes untouched. Each estimate is
  sent at most once, never queued: nothing stale is ever sent, not after a reconnect either.
* A position step over ``auto_reset_step_m`` (2 m) that the estimate's own ``reset_counter``
  does not announce bumps ours, so the EKF resets rather than refusing the step for seconds.
* Latency: ``time_usec`` is the publish time on the link clock; publish-to-wire is < 1 ms
  (tools/bench_mavlink.py). The age of an estimate when published (tracker window + the
  emission-time correction) is what VISO_DELAY_MS (<= 250 ms) / EKF2_EV_DELAY (<= 300 ms) must
  be set to; ``aim-mav audit --latency-ms`` checks them against that budget.
* Track events as STATUSTEXT: acquired, NLoS, LoS, lost, re-acquired. Lost (status "lost",
  or no estimate for ``lost_timeout_s``) stops external navigation; re-acquisition bumps
  ``reset_counter`` so the EKF resets to the new position instead of refusing the jump.
* ADSB_VEHICLE per track to GCS outputs, >= 1 Hz, stable ICAO address per track.
* Peer tracking per output: heartbeat timeout (``peer_timeout_s``), reboot (SYSTEM_TIME
  ``time_boot_ms`` going back or running slow, or the peer's sequence restarting), TCP reconnect (SITL closes its TCP port on reboot): each
  restarts the origin handshake; the link thread never dies on bad input.
* A tlog of every frame sent and received.
"""

from __future__ import annotations

import math
import threading
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from aim_mav.config import GeodeticOrigin
from aim_mav.errors import ConfigError, LinkError
from aim_mav.mavlink._dialect import mavlink, new_mav
from aim_mav.mavlink.clock import LinkClock, MonotonicClock

from aim_mav.mavlink.messages import (
    DEFAULT_MESSAGES, FLAVORS, MESSAGE_KINDS, Flavor, MessageKind, adsb_vehicle, encode_estimate, statustext,
)
from aim_mav.mavlink.tlog import TlogWriter
from aim_mav.mavlink.transport import Transport, open_transport
from aim_mav.records import Estimate

__all__ = ["Bridge", "OutputSpec", "PublishResult", "OutputStatus", "BridgeStatus", "load_signing_key"]

Role = Literal["autopilot", "gcs", "both"]
SIGNING_EPOCH_UNIX_S = 1420070400  # 2015-01-01, MAVLink 2 signing timestamps count 10 µs from here


def load_signing_key(path: str | Path) -> bytes:
    """A MAVLink 2 signing key file: 32 raw bytes, or 64 hexadecimal characters (whitespace ignored)."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except FileNotFoundError as err:
        raise ConfigError(f"{p}: no such signing key file") from err
    if len(data) == 32:
        return data
    text = data.decode("ascii", "replace").strip()
    try:
        key = bytes.fromhex("".join(text.split()))
    except ValueError as err:
        raise ConfigError(f"{p}: signing key must be 32 raw bytes or 64 hex characters") from err
    if len(key) != 32:
        raise ConfigError(f"{p}: signing key is {len(key)} bytes; MAVLink 2 signing needs 32")
    return key


def _reject_unsigned(_mav: Any, _msg_id: int) -> bool:
    """Signing on: an unsigned (or badly signed) incoming message is refused, and counted."""
    return False


@dataclass(frozen=True)
class OutputSpec:
    """One link: ``role`` "autopilot" gets external nav, origin and timesync; "gcs" gets ADSB
    markers; "both" (the default for a bare connection string) gets everything."""

    url: str
    role: Role = "both"


@dataclass(frozen=True)
class PublishResult:
    sent: bool
    reason: str            # "sent", "stale", "rate", "lost", "coasting", "not ready", "non-finite", "other track"
    time_usec: int = 0
    n_outputs: int = 0
    reset_counter: int = 0


@dataclass(frozen=True)
class OutputStatus:
    url: str
    role: str
    transport_connected: bool
    peer_alive: bool
    peer_system: int | None
    origin_reported: bool
    autopilot_origin: tuple[float, float, float] | None
    reconnects: int
    reboots_detected: int
    link_losses: int
    heartbeat_age_s: float
    timesync_offset_ns: float | None
    timesync_rtt_ms: float | None
    frames_in: int
    bad_frames: int
    unsigned_rejected: int
    ready_since_mono_s: float | None


@dataclass(frozen=True)
class BridgeStatus:
    outputs: tuple[OutputStatus, ...]
    sent: dict[str, int]           # message type -> count
    dropped: dict[str, int]        # reason -> count
    reset_counter_offset: int
    events: tuple[str, ...]


@dataclass
class _TrackState:
    state: str = "new"            # new | tracking | lost
    los: bool = True
    last_t_s: float = -math.inf
    last_clock_s: float = -math.inf
    last_adsb_clock_s: float = -math.inf


class _Output:
    def __init__(self, spec: OutputSpec, transport: Transport, rx: Any) -> None:
        self.spec = spec
        self.transport = transport
        self.rx = rx
        self.lock = threading.Lock()
        self.peer_system: int | None = None
        self.peer_component: int | None = None
        self.peer_is_autopilot = False
        self.ts_pending: dict[int, int] = {}
        self.last_hb_mono = -math.inf
        self.peer_alive = False
        self.origin_reported = False
        self.autopilot_origin: tuple[float, float, float] | None = None
        self.next_origin_mono = 0.0
        self.next_hb_mono = 0.0
        self.next_ts_mono = 0.0
        self.last_boot_ms: int | None = None
        self.last_boot_mono = 0.0
        self.last_seq: int | None = None
        self.seen_reconnects = 0
        self.reboots = 0
        self.link_losses = 0
        self.ts_offset_ns: float | None = None
        self.ts_rtt_ms: float | None = None
        self.frames_in = 0
        self.bad = 0
        self.ready_since: float | None = None

    @property
    def wants_nav(self) -> bool:
        return self.spec.role in ("autopilot", "both")

    @property
    def wants_gcs(self) -> bool:
        return self.spec.role in ("gcs", "both")


class Bridge:
    """See the module docstring. All times in seconds; ``clock`` stamps every message."""

    def __init__(
        self, outputs: Sequence[str | OutputSpec], *, flavor: Flavor = "ardupilot",
        origin: GeodeticOrigin | None = None, messages: Sequence[MessageKind] | None = None,
        clock: LinkClock | None = None, signing_key: bytes | None = None, tlog: str | Path | None = None,
        system_id: int = 1, component_id: int | None = None, target_system: int | None = None,
        max_rate_hz: float = 45.0, heartbeat_hz: float = 1.0, origin_retry_s: float = 1.0,
        timesync_interval_s: float = 1.0, peer_timeout_s: float = 3.0, lost_timeout_s: float = 1.0,
        adsb: bool = True, adsb_interval_s: float = 0.5, icao_base: int = 0xA1E000,
        wait_for_origin: bool = True, send_coasting: bool = False, nav_track_id: int | None = None,
        poll_s: float = 0.005, on_message: Callable[[str, Any], None] | None = None,
        auto_reset_step_m: float | None = 2.0,
    ) -> None:
        m = mavlink()
        if flavor not in FLAVORS:
            raise ConfigError(f"flavor {flavor!r}: expected one of {', '.join(FLAVORS)}")
        if not 20.0 <= max_rate_hz <= 50.0:
            raise ConfigError(f"max_rate_hz={max_rate_hz}: expected 20..50 Hz (ArduPilot drops samples < 20 ms apart)")
        if heartbeat_hz < 1.0:
            raise ConfigError(f"heartbeat_hz={heartbeat_hz}: expected >= 1 Hz")
        if not 0.0 < adsb_interval_s <= 1.0:
            raise ConfigError(f"adsb_interval_s={adsb_interval_s}: expected 0 < interval <= 1 s (QGC needs >= 1 Hz)")
        kinds = tuple(DEFAULT_MESSAGES[flavor] if messages is None else messages)
        for k in kinds:
            if k not in MESSAGE_KINDS:
                raise ConfigError(f"message kind {k!r}: expected one of {', '.join(MESSAGE_KINDS)}")
        if "gps_input" in kinds and origin is None:
            raise ConfigError("GPS_INPUT needs a geodetic origin (site or manifest 'origin')")
        if signing_key is not None and len(signing_key) != 32:
            raise ConfigError(f"signing key is {len(signing_key)} bytes; MAVLink 2 signing needs 32")
        specs = [OutputSpec(o) if isinstance(o, str) else o for o in outputs]
        if not specs:
            raise ConfigError("a Bridge needs at least one output connection string")
        self.flavor: Flavor = flavor
        self.origin = origin
        self.messages = kinds
        self.clock = clock or MonotonicClock()
        self.system_id = system_id
        self.component_id = m.MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY if component_id is None else component_id
        self.target_system = target_system
        self.min_interval_s = 1.0 / max_rate_hz
        self.heartbeat_interval_s = 1.0 / heartbeat_hz
        self.origin_retry_s = origin_retry_s
        self.timesync_interval_s = timesync_interval_s
        self.peer_timeout_s = peer_timeout_s
        self.lost_timeout_s = lost_timeout_s
        self.adsb = adsb and origin is not None
        self.adsb_interval_s = adsb_interval_s
        self.icao_base = icao_base
        self.wait_for_origin = wait_for_origin and origin is not None
        self.send_coasting = send_coasting
        self.nav_track_id = nav_track_id
        self.poll_s = poll_s
        self.on_message = on_message
        self.signing_key = signing_key
        self.auto_reset_step_m = auto_reset_step_m
        self._last_nav: tuple[tuple[float, float, float], int] | None = None  # (position, estimate reset_counter)

        self._tx_lock = threading.Lock()
        self._state_lock = threading.RLock()
        self._mav = new_mav(system_id, self.component_id)
        if signing_key is not None:
            self._setup_signing(self._mav)
            self._mav.signing.sign_outgoing = True
        self._tlog = TlogWriter(tlog) if tlog is not None else None
        self._outputs: list[_Output] = []
        try:
            for s in specs:
                rx = new_mav(system_id, self.component_id)
                if signing_key is not None:
                    self._setup_signing(rx)
                    rx.signing.allow_unsigned_callback = _reject_unsigned
                self._outputs.append(_Output(s, open_transport(s.url), rx))
        except LinkError:
            for o in self._outputs:
                o.transport.close()
            raise
        self._tracks: dict[int, _TrackState] = {}
        self._resets = 0
        self._last_nav_clock_s = -math.inf
        self._sent: Counter[str] = Counter()
        self._dropped: Counter[str] = Counter()
        self._events: list[str] = []
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._next_lost_check_mono = 0.0

    def _setup_signing(self, mav: Any) -> None:
        mav.signing.secret_key = self.signing_key
        mav.signing.link_id = 0
        mav.signing.timestamp = int((time.time() - SIGNING_EPOCH_UNIX_S) * 1e5)

    # -- lifecycle -------------------------------------------------------------------------
    def start(self) -> Bridge:
        if self._threads:
            return self
        for o in self._outputs:
            t = threading.Thread(target=self._run_output, args=(o,), name=f"aim-mav link {o.spec.url}", daemon=True)
            t.start()
            self._threads.append(t)
        return self

    def close(self) -> None:
        self._stop.set()
        for t in self._threads:
            t.join(timeout=2.0)
        for o in self._outputs:
            o.transport.close()
        if self._tlog is not None:
            self._tlog.close()

    def __enter__(self) -> Bridge:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def wait_ready(self, timeout_s: float) -> bool:
        """Wait until every autopilot output has a live peer (and its origin, if one is configured)."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if all(self._ready(o) for o in self._outputs if o.wants_nav):
                return True
            time.sleep(0.01)
        return False

    # -- sending ---------------------------------------------------------------------------
    def _send(self, msg: Any, outputs: Sequence[_Output]) -> int:
        with self._tx_lock:
            buf = bytes(msg.pack(self._mav))
            self._mav.seq = (self._mav.seq + 1) % 256
            n = 0
            for o in outputs:
                if o.transport.send(buf):
                    n += 1
            if n:
                self._sent[msg.get_type()] += 1
                if self._tlog is not None:
                    self._tlog.write(buf)
        return n

    def send_message(self, msg: Any, *, role: Literal["autopilot", "gcs", "all"] = "autopilot") -> int:
        """Send any pymavlink message object (e.g. COMMAND_LONG) to the outputs of ``role``;
        it is stamped with our ids, signed if signing is on, and logged. Returns outputs written."""
        outs = [o for o in self._outputs if role == "all" or (o.wants_nav if role == "autopilot" else o.wants_gcs)]
        return self._send(msg, outs)

    def statustext(self, text: str, *, severity: int | None = None) -> None:
        """Send STATUSTEXT to every output and remember it in :attr:`BridgeStatus.events`."""
        with self._state_lock:
            self._events.append(text)
        self._send(statustext(text, severity=severity), self._outputs)

    def _ready(self, o: _Output) -> bool:
        """A live peer, and (with an origin configured) an autopilot that acknowledged it."""
        if not o.peer_alive:
            return False
        if self.wait_for_origin and o.peer_is_autopilot and not o.origin_reported:
            return False
        return True

    def publish(self, e: Estimate) -> PublishResult:
        """Send one estimate (see the module docstring for when it is *not* sent, and why)."""
        m = mavlink()
        with self._state_lock:
            # the timestamp is taken first and the rate decided on it, so the spacing the
            # autopilot sees in time_usec is exactly the spacing enforced here
            usec = self.clock.now_us()
            now_s = usec * 1e-6
            self._check_lost(now_s)
            tr = self._tracks.setdefault(e.track_id, _TrackState())
            finite = all(math.isfinite(x) for x in (*e.position_m, e.t_s))
            if not finite:
                return self._drop("non-finite")
            if e.t_s <= tr.last_t_s:
                return self._drop("stale")
            tr.last_t_s = e.t_s
            if e.status == "lost":
                if tr.state == "tracking":
                    self._event(tr, e.track_id, "lost")
                return self._drop("lost")
            tr.last_clock_s = now_s
            if tr.state == "new":
                self._event(tr, e.track_id, "acquired")
            elif tr.state == "lost":
                self._resets += 1
                if e.track_id == self.nav_track_id:
                    self._last_nav = None  # this reset already covers the jump
                self._event(tr, e.track_id, "re-acquired")
            if tr.los and not e.los:
                tr.los = False
                self.statustext(f"aim-mav: track {e.track_id} NLoS", severity=m.MAV_SEVERITY_NOTICE)
            elif not tr.los and e.los:
                tr.los = True
                self.statustext(f"aim-mav: track {e.track_id} LoS", severity=m.MAV_SEVERITY_INFO)
            gcs = [o for o in self._outputs if o.wants_gcs]
            if self.adsb and gcs and now_s - tr.last_adsb_clock_s >= self.adsb_interval_s:
                tr.last_adsb_clock_s = now_s
                assert self.origin is not None
                self._send(adsb_vehicle(e, origin=self.origin, icao_base=self.icao_base), gcs)
            if self.nav_track_id is None:
                self.nav_track_id = e.track_id
            if e.track_id != self.nav_track_id:
                return self._drop("other track")
            if e.status == "coasting" and not self.send_coasting:
                return self._drop("coasting")
            if now_s - self._last_nav_clock_s < self.min_interval_s - 1e-9:
                return self._drop("rate")
            targets = [o for o in self._outputs if o.wants_nav and self._ready(o)]
            if not targets:
                return self._drop("not ready")
            self._last_nav_clock_s = now_s
            if (self.auto_reset_step_m is not None and self._last_nav is not None
                    and self._last_nav[1] == e.reset_counter
                    and math.dist(self._last_nav[0], e.position_m) > self.auto_reset_step_m):
                # the estimate jumped but its source did not say so: bump reset_counter so the
                # EKF resets instead of refusing the step (DESIGN.md rule 7)
                self._resets += 1
                self._events.append(f"position step of {math.dist(self._last_nav[0], e.position_m):.1f} m: "
                                    "reset_counter bumped")
            self._last_nav = (e.position_m, e.reset_counter)
            rc = (e.reset_counter + self._resets) % 256
            msgs = encode_estimate(e, time_usec=usec, reset_counter=rc, flavor=self.flavor,
                                   messages=self.messages, origin=self.origin)
            n = 0
            for msg in msgs:  # still under the state lock: time_usec goes out in order
                n = max(n, self._send(msg, targets))
        return PublishResult(n > 0, "sent" if n else "write failed", usec, n, rc)

    def _drop(self, reason: str) -> PublishResult:
        self._dropped[reason] += 1
        return PublishResult(False, reason)

    def _event(self, tr: _TrackState, track_id: int, what: str) -> None:
        m = mavlink()
        tr.state = "lost" if what == "lost" else "tracking"
        sev = m.MAV_SEVERITY_WARNING if what == "lost" else m.MAV_SEVERITY_INFO
        self.statustext(f"aim-mav: track {track_id} {what}", severity=sev)

    def _check_lost(self, now_s: float) -> None:
        for tid, tr in self._tracks.items():
            if tr.state == "tracking" and now_s - tr.last_clock_s > self.lost_timeout_s:
                self._event(tr, tid, "lost")

    # -- per-output link thread --------------------------------------------------------------
    def _run_output(self, o: _Output) -> None:
        while not self._stop.is_set():
            try:
                self._step(o)
            except Exception as err:  # never let the link die; count it
                o.bad += 1
                with self._state_lock:
                    self._events.append(f"link error on {o.spec.url}: {err!r}")
                time.sleep(self.poll_s)

    def _step(self, o: _Output) -> None:
        chunks = o.transport.recv(self.poll_s)
        for data in chunks:
            try:
                msgs = o.rx.parse_buffer(data) or []
            except Exception:
                o.bad += 1
                rx = new_mav(self.system_id, self.component_id)
                if self.signing_key is not None:
                    self._setup_signing(rx)
                    rx.signing.allow_unsigned_callback = _reject_unsigned
                rx.signing.reject_count = o.rx.signing.reject_count
                o.rx = rx
                continue
            for msg in msgs:
                if msg.get_type() == "BAD_DATA":
                    o.bad += 1
                    continue
                o.frames_in += 1
                if self._tlog is not None:
                    self._tlog.write(bytes(msg.get_msgbuf()))
                self._handle(o, msg)
        self._periodic(o)

    def _handle(self, o: _Output, msg: Any) -> None:
        m = mavlink()
        t = msg.get_type()
        src, comp = msg.get_srcSystem(), msg.get_srcComponent()
        if (src, comp) == (self.system_id, self.component_id):
            return  # our own echo (a shared UDP bus)
        now = time.monotonic()
        if (src, comp) == (o.peer_system, o.peer_component) and o.peer_alive:
            # a reboot also restarts the peer's MAVLink sequence: a fresh low number well behind
            # the last one (a reordered or lost datagram moves it by a few, not dozens)
            seq = msg.get_seq()
            if o.last_seq is not None and seq < 8 and 16 <= (o.last_seq - seq) % 256 <= 200:
                self._reboot(o, f"peer {src} rebooted (sequence restarted at {seq} after {o.last_seq})")
            o.last_seq = seq
        if t == "HEARTBEAT":
            # the peer of an output is its autopilot; a GCS (or anything else) only until an
            # autopilot speaks up, and never replacing a live autopilot
            is_autopilot = msg.autopilot != m.MAV_AUTOPILOT_INVALID
            if o.peer_system is None or not o.peer_alive or (is_autopilot and not o.peer_is_autopilot):
                if (o.peer_system, o.peer_component) != (src, comp):
                    o.peer_system, o.peer_component, o.peer_is_autopilot = src, comp, is_autopilot
                    o.origin_reported = False
            if (src, comp) == (o.peer_system, o.peer_component):
                if not o.peer_alive:
                    o.peer_alive = True
                    o.next_origin_mono = 0.0
                    o.next_ts_mono = 0.0
                    if o.last_hb_mono > -math.inf:
                        with self._state_lock:
                            self._events.append(f"peer {src} back on {o.spec.url}")
                o.last_hb_mono = now
        elif t == "SYSTEM_TIME" and src == o.peer_system:
            # a reboot restarts the boot clock: it went back, or it ran >= 250 ms slower than ours
            if o.last_boot_ms is not None:
                expected_ms = o.last_boot_ms + (now - o.last_boot_mono) * 1000.0
                if msg.time_boot_ms < o.last_boot_ms or msg.time_boot_ms < expected_ms - 250.0:
                    self._reboot(o, f"peer {src} rebooted (time_boot_ms {msg.time_boot_ms}, expected "
                                    f"{expected_ms:.0f})")
            o.last_boot_ms = msg.time_boot_ms
            o.last_boot_mono = now
        elif t == "GPS_GLOBAL_ORIGIN" and src == o.peer_system:
            o.autopilot_origin = (msg.latitude * 1e-7, msg.longitude * 1e-7, msg.altitude * 1e-3)
            if not o.origin_reported:
                o.origin_reported = True
                self._check_origin(o)
        elif t == "STATUSTEXT" and src == o.peer_system:
            text = msg.text if isinstance(msg.text, str) else msg.text.decode("ascii", "replace")
            with self._state_lock:
                self._events.append(f"autopilot: {text}")
        elif t == "TIMESYNC":
            if msg.tc1 == 0:
                self._send(m.MAVLink_timesync_message(tc1=self.clock.now_ns(), ts1=msg.ts1), [o])
            else:
                sent_ns = o.ts_pending.pop(msg.ts1, None)
                if sent_ns is not None:
                    now_ns = self.clock.now_ns()
                    o.ts_rtt_ms = (now_ns - msg.ts1) * 1e-6
                    o.ts_offset_ns = (2 * msg.tc1 - (msg.ts1 + now_ns)) / 2.0
        if o.wants_nav and self._ready(o) and o.ready_since is None:
            o.ready_since = now
        if self.on_message is not None:
            self.on_message(o.spec.url, msg)

    def _check_origin(self, o: _Output) -> None:
        if self.origin is None or o.autopilot_origin is None:
            return
        lat, lon, alt = o.autopilot_origin
        from aim_mav.mavlink.frames import geodetic_to_enu

        d = math.dist((0.0, 0.0, 0.0), geodetic_to_enu(lat, lon, alt, self.origin))
        if d > 0.5:
            self.statustext(f"aim-mav: EKF origin {d:.0f} m off site origin", severity=mavlink().MAV_SEVERITY_WARNING)

    def _reboot(self, o: _Output, why: str) -> None:
        o.reboots += 1
        self._peer_reset(o, why)

    def _peer_reset(self, o: _Output, why: str) -> None:
        o.origin_reported = False
        o.ready_since = None
        o.next_origin_mono = 0.0
        o.next_ts_mono = 0.0
        o.last_boot_ms = None
        o.last_seq = None
        with self._state_lock:
            self._resets += 1
            self._events.append(why)

    def _periodic(self, o: _Output) -> None:
        m = mavlink()
        now = time.monotonic()
        if o is self._outputs[0] and now >= self._next_lost_check_mono:
            # a tracker that stops publishing altogether still gets its track declared lost
            self._next_lost_check_mono = now + 0.1
            with self._state_lock:
                self._check_lost(self.clock.peek_s())
        if o.transport.reconnects != o.seen_reconnects:
            o.seen_reconnects = o.transport.reconnects
            self._peer_reset(o, f"reconnected {o.spec.url}")
        if o.peer_alive and now - o.last_hb_mono > self.peer_timeout_s:
            o.peer_alive = False
            o.link_losses += 1
            self._peer_reset(o, f"peer {o.peer_system} silent for {self.peer_timeout_s:.1f} s on {o.spec.url}")
        if now >= o.next_hb_mono:
            o.next_hb_mono = now + self.heartbeat_interval_s
            self._send(m.MAVLink_heartbeat_message(
                type=m.MAV_TYPE_ONBOARD_CONTROLLER, autopilot=m.MAV_AUTOPILOT_INVALID, base_mode=0, custom_mode=0,
                system_status=m.MAV_STATE_ACTIVE, mavlink_version=3), [o])
        if not (o.wants_nav and o.peer_alive):
            return
        target = self.target_system if self.target_system is not None else o.peer_system
        if (self.origin is not None and o.peer_is_autopilot and not o.origin_reported and now >= o.next_origin_mono
                and target is not None):
            o.next_origin_mono = now + self.origin_retry_s
            lat = int(round(self.origin.lat_deg * 1e7))
            lon = int(round(self.origin.lon_deg * 1e7))
            alt_mm = int(round(self.origin.alt_m * 1000))
            usec = self.clock.now_us()
            self._send(m.MAVLink_set_gps_global_origin_message(
                target_system=target, latitude=lat, longitude=lon, altitude=alt_mm, time_usec=usec), [o])
            self._send(m.MAVLink_set_home_position_message(
                target_system=target, latitude=lat, longitude=lon, altitude=alt_mm, x=0.0, y=0.0, z=0.0,
                q=[1.0, 0.0, 0.0, 0.0], approach_x=0.0, approach_y=0.0, approach_z=0.0, time_usec=usec), [o])
        if now >= o.next_ts_mono:
            o.next_ts_mono = now + self.timesync_interval_s
            ts1 = self.clock.now_ns()
            o.ts_pending[ts1] = ts1
            if len(o.ts_pending) > 32:
                o.ts_pending.pop(next(iter(o.ts_pending)))
            self._send(m.MAVLink_timesync_message(tc1=0, ts1=ts1), [o])

    # -- status ------------------------------------------------------------------------------
    def local_ports(self) -> tuple[int | None, ...]:
        """The local UDP/TCP port of each output (where its replies, or anyone, reach us)."""
        return tuple(getattr(o.transport, "local_port", lambda: None)() for o in self._outputs)

    def alive(self) -> bool:
        """True while every link thread runs."""
        return bool(self._threads) and all(t.is_alive() for t in self._threads)

    def status(self) -> BridgeStatus:
        now = time.monotonic()
        outs = tuple(
            OutputStatus(
                url=o.spec.url, role=o.spec.role, transport_connected=o.transport.connected(), peer_alive=o.peer_alive,
                peer_system=o.peer_system, origin_reported=o.origin_reported, autopilot_origin=o.autopilot_origin,
                reconnects=o.transport.reconnects, reboots_detected=o.reboots, link_losses=o.link_losses,
                heartbeat_age_s=now - o.last_hb_mono, timesync_offset_ns=o.ts_offset_ns, timesync_rtt_ms=o.ts_rtt_ms,
                frames_in=o.frames_in, bad_frames=o.bad, unsigned_rejected=o.rx.signing.reject_count,
                ready_since_mono_s=o.ready_since,
            )
            for o in self._outputs
        )
        with self._state_lock:
            return BridgeStatus(outs, dict(self._sent), dict(self._dropped), self._resets, tuple(self._events))


