"""A mock autopilot: heartbeats like ArduPilot or PX4 and judges what it receives.

It listens on a connection string (``udpin:127.0.0.1:14560``, ``tcpin:127.0.0.1:5760``;
port 0 picks a free port, see :attr:`MockAutopilot.connect_url`), and:

* sends HEARTBEAT (1 Hz) as a quadrotor with the flavor's autopilot id, SYSTEM_TIME (1 Hz,
  ``time_boot_ms`` restarts on :meth:`reboot`), EKF_STATUS_REPORT and LOCAL_POSITION_NED
  (the last accepted position), GPS_GLOBAL_ORIGIN once the origin is set, TIMESYNC requests;
* answers TIMESYNC, SET_GPS_GLOBAL_ORIGIN (ArduPilot keeps the first origin only),
  SET_HOME_POSITION, PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET (so ``aim-mav audit``
  can be tested);
* checks every external-navigation message with :class:`~aim_mav.mavlink.acceptance.ExtNavChecker`
  and counts accepted and rejected messages, with the reason for each rejection
  (:class:`MockReport`).

Runs in a thread (:meth:`start` / :meth:`stop`, or ``with MockAutopilot(...) as ap:``) and as
the ``aim-mav mock-autopilot`` verb. :meth:`pause` / :meth:`resume` make it vanish and come
back (TCP clients dropped, nothing sent or heard); :meth:`reboot` restarts it with a new
MAVLink sequence, a new boot time and no origin, like a real reboot.
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections import Counter
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from aim_mav.mavlink._dialect import mavlink, new_mav
from aim_mav.mavlink.acceptance import EXT_NAV_TYPES, ExtNavChecker
from aim_mav.mavlink.params import DEFAULT_PARAMS
from aim_mav.mavlink.tlog import TlogWriter
from aim_mav.mavlink.transport import Transport, open_transport

__all__ = ["MockAutopilot", "MockReport", "AcceptedPosition"]

MAX_LISTED_REJECTIONS = 500


@dataclass(frozen=True)
class AcceptedPosition:
    msg_type: str
    time_usec: int
    north_m: float
    east_m: float
    down_m: float
    reset_counter: int
    received_mono_s: float


@dataclass(frozen=True)
class MockReport:
    flavor: str
    n_accepted: int
    n_rejected: int
    accepted: dict[str, int]
    rejected: dict[str, int]               # reason -> count
    rejections: tuple[dict[str, Any], ...]  # first MAX_LISTED_REJECTIONS: type, time_usec, reason
    origin: tuple[float, float, float] | None
    home_set: bool
    origin_messages: int
    heartbeats_received: int
    peer_components: tuple[int, ...]
    peer_mav_types: tuple[int, ...]
    timesync_answered: int
    timesync_replies: int
    statustexts: tuple[str, ...]
    bad_frames: int
    unsigned_rejected: int
    resets_seen: int
    reboots: int
    rates_hz: dict[str, float]
    silent_resets: int = 0                  # refused steps the EKF gave in to after 3 s
    position_noise_m: float = float("nan")  # median 1-sigma the EKF would use (see MockAutopilot)
    positions: tuple[AcceptedPosition, ...] = field(default=(), repr=False)

    @property
    def rate_window_ok(self) -> bool:
        """Every external-nav stream at a median 20..50 Hz (DESIGN.md rule 3)."""
        return bool(self.rates_hz) and all(20.0 <= r <= 50.0 for r in self.rates_hz.values())

    @property
    def acceptance(self) -> float:
        n = self.n_accepted + self.n_rejected
        return self.n_accepted / n if n else float("nan")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d.pop("positions")
        d["acceptance"] = self.acceptance
        d["rate_window_ok"] = self.rate_window_ok
        return d

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, default=str)


class MockAutopilot:
    """See the module docstring. ``params``: served parameters (default: the flavor's
    factory defaults in :data:`aim_mav.mavlink.params.DEFAULT_PARAMS`)."""

    def __init__(
        self, listen: str = "udpin:127.0.0.1:0", *, flavor: str = "ardupilot", system_id: int = 1,
        component_id: int = 1, params: dict[str, float] | None = None, require_origin: bool = True,
        signing_key: bytes | None = None, heartbeat_hz: float = 1.0, tlog: str | None = None,
        max_step_m: float = 2.0, keep_positions: bool = True, ignore_first_origins: int = 0,
    ) -> None:
        if flavor not in ("ardupilot", "px4"):
            raise ValueError(f"{flavor=} must be 'ardupilot' or 'px4'")
        self.flavor = flavor
        self.system_id = system_id
        self.component_id = component_id
        self.listen = listen
        self.heartbeat_hz = heartbeat_hz
        self.signing_key = signing_key
        self.keep_positions = keep_positions
        self.ignore_first_origins = ignore_first_origins  # simulate lost SET_GPS_GLOBAL_ORIGIN messages
        self.params: dict[str, float] = dict(DEFAULT_PARAMS[flavor] if params is None else params)
        self.checker = ExtNavChecker(flavor, require_origin=require_origin, max_step_m=max_step_m)
        self._transport: Transport = open_transport(listen)
        self._tlog = TlogWriter(tlog) if tlog else None
        self._lock = threading.RLock()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._paused = False
        self._reboots = 0
        self._new_boot()
        self._accepted: Counter[str] = Counter()
        self._rejected: Counter[str] = Counter()
        self._rejections: list[dict[str, Any]] = []
        self._positions: list[AcceptedPosition] = []
        self._origin: tuple[float, float, float] | None = None
        self._home = False
        self._origin_msgs = 0
        self._hb = 0
        self._peer_comps: set[int] = set()
        self._peer_types: set[int] = set()
        self._ts_answered = 0
        self._ts_replies = 0
        self._texts: list[str] = []
        self._bad = 0
        self._said_using = False
        self._had_peer = False
        self._noise_m: list[float] = []

    # -- lifecycle ----------------------------------------------------------------------
    def _new_boot(self) -> None:
        self._mav = new_mav(self.system_id, self.component_id)
        self._rx = new_mav(self.system_id, self.component_id)
        if self.signing_key is not None:
            for m in (self._mav, self._rx):
                m.signing.secret_key = self.signing_key
                m.signing.link_id = 1
                m.signing.timestamp = int((time.time() - 1420070400) * 1e5)
            self._mav.signing.sign_outgoing = True
            self._rx.signing.allow_unsigned_callback = lambda _mav, _msg_id: False  # refuse, and count
        self._boot_mono = time.monotonic()
        self._next_hb = 0.0
        self._next_slow = 0.0
        self._next_fast = 0.0

    @property
    def port(self) -> int:
        return self._transport.local_port()  # type: ignore[attr-defined]

    @property
    def connect_url(self) -> str:
        """The connection string a bridge should use to reach this mock."""
        kind = self._transport.endpoint.kind
        host = self._transport.endpoint.host
        host = "127.0.0.1" if host in ("0.0.0.0", "") else host
        return f"{'udpout' if kind == 'udpin' else 'tcp'}:{host}:{self.port}"

    def start(self) -> MockAutopilot:
        self._thread = threading.Thread(target=self._run, name=f"mock-{self.flavor}", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self._transport.close()
        if self._tlog is not None:
            self._tlog.close()

    def __enter__(self) -> MockAutopilot:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def run_for(self, duration_s: float | None) -> MockReport:
        """Run in this thread for ``duration_s`` (None: until KeyboardInterrupt)."""
        end = math.inf if duration_s is None else time.monotonic() + duration_s
        try:
            while time.monotonic() < end and not self._stop.is_set():
                self._step(0.01)
        finally:
            self._transport.close()
            if self._tlog is not None:
                self._tlog.close()
        return self.report()

    def pause(self) -> None:
        """Vanish: drop TCP clients; send and hear nothing until :meth:`resume`."""
        with self._lock:
            self._paused = True
            drop = getattr(self._transport, "drop_clients", None)
            if drop:
                drop()

    def resume(self) -> None:
        with self._lock:
            self._paused = False

    def reboot(self) -> None:
        """Restart: new sequence numbers and boot time, origin forgotten, TCP clients dropped."""
        with self._lock:
            drop = getattr(self._transport, "drop_clients", None)
            if drop:
                drop()
            self._reboots += 1
            self._new_boot()
            self.checker.reset()
            self._origin = None
            self._home = False
            self._said_using = False

    # -- report -------------------------------------------------------------------------
    def report(self) -> MockReport:
        with self._lock:
            return MockReport(
                flavor=self.flavor, n_accepted=sum(self._accepted.values()), n_rejected=sum(self._rejected.values()),
                accepted=dict(self._accepted), rejected=dict(self._rejected), rejections=tuple(self._rejections),
                origin=self._origin, home_set=self._home, origin_messages=self._origin_msgs,
                heartbeats_received=self._hb, peer_components=tuple(sorted(self._peer_comps)),
                peer_mav_types=tuple(sorted(self._peer_types)), timesync_answered=self._ts_answered,
                timesync_replies=self._ts_replies, statustexts=tuple(self._texts), bad_frames=self._bad,
                unsigned_rejected=self._rx.signing.reject_count, resets_seen=self.checker.resets,
                reboots=self._reboots, rates_hz=self.checker.rates_hz(), positions=tuple(self._positions),
                silent_resets=self.checker.silent_resets,
                position_noise_m=float(np.median(self._noise_m)) if self._noise_m else float("nan"),
            )

    # -- loop ---------------------------------------------------------------------------
    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                self._step(0.005)
            except Exception as err:  # keep serving; a test will see the count
                with self._lock:
                    self._bad += 1
                    self._texts.append(f"mock internal error: {err!r}")

    def _step(self, timeout_s: float) -> None:
        chunks = self._transport.recv(timeout_s)
        with self._lock:
            if self._paused:
                return
            for data in chunks:
                try:
                    msgs = self._rx.parse_buffer(data) or []
                except Exception:
                    self._rx = new_mav(self.system_id, self.component_id)
                    self._bad += 1
                    continue
                for msg in msgs:
                    if msg.get_type() == "BAD_DATA":
                        self._bad += 1
                        continue
                    if self._tlog is not None:
                        self._tlog.write(bytes(msg.get_msgbuf()))
                    self._handle(msg)
            connected = self._transport.connected()
            if connected and not self._had_peer:  # a new peer: greet it at once
                self._next_hb = self._next_slow = 0.0
            self._had_peer = connected
            self._periodic()

    def _send(self, msg: Any) -> None:
        buf = bytes(msg.pack(self._mav))
        self._mav.seq = (self._mav.seq + 1) % 256
        if self._transport.send(buf) and self._tlog is not None:
            self._tlog.write(buf)

    def _boot_ms(self) -> int:
        return int((time.monotonic() - self._boot_mono) * 1000)

    def _periodic(self) -> None:
        m = mavlink()
        now = time.monotonic()
        if now >= self._next_hb:
            self._next_hb = now + 1.0 / self.heartbeat_hz
            ap = m.MAV_AUTOPILOT_ARDUPILOTMEGA if self.flavor == "ardupilot" else m.MAV_AUTOPILOT_PX4
            self._send(m.MAVLink_heartbeat_message(
                type=m.MAV_TYPE_QUADROTOR, autopilot=ap, base_mode=m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                custom_mode=0, system_status=m.MAV_STATE_STANDBY, mavlink_version=3))
        if now >= self._next_slow:
            self._next_slow = now + 1.0
            self._send(m.MAVLink_system_time_message(time_unix_usec=int(time.time() * 1e6), time_boot_ms=self._boot_ms()))
            self._send(m.MAVLink_timesync_message(tc1=0, ts1=time.monotonic_ns()))
            if self._origin is not None:
                lat, lon, alt = self._origin
                self._send(m.MAVLink_gps_global_origin_message(
                    latitude=int(round(lat * 1e7)), longitude=int(round(lon * 1e7)), altitude=int(round(alt * 1000))))
        if now >= self._next_fast:
            self._next_fast = now + 0.1
            fusing = bool(self._positions) and (now - self._positions[-1].received_mono_s) < 0.5
            flags = 0x033F if fusing else 0x0000
            self._send(m.MAVLink_ekf_status_report_message(
                flags=flags, velocity_variance=0.1, pos_horiz_variance=0.1, pos_vert_variance=0.1,
                compass_variance=0.1, terrain_alt_variance=0.0, airspeed_variance=0.0))
            if self._positions:
                p = self._positions[-1]
                self._send(m.MAVLink_local_position_ned_message(
                    time_boot_ms=self._boot_ms(), x=p.north_m, y=p.east_m, z=p.down_m, vx=0.0, vy=0.0, vz=0.0))

    def _handle(self, msg: Any) -> None:
        m = mavlink()
        t = msg.get_type()
        if t == "HEARTBEAT":
            self._hb += 1
            self._peer_comps.add(msg.get_srcComponent())
            self._peer_types.add(msg.type)
        elif t == "TIMESYNC":
            if msg.tc1 == 0:
                self._send(m.MAVLink_timesync_message(tc1=time.monotonic_ns(), ts1=msg.ts1))
                self._ts_answered += 1
            else:
                self._ts_replies += 1
        elif t == "SET_GPS_GLOBAL_ORIGIN":
            if msg.target_system != self.system_id:
                self._texts.append(f"SET_GPS_GLOBAL_ORIGIN for system {msg.target_system} ignored")
                return
            self._origin_msgs += 1
            if self._origin_msgs <= self.ignore_first_origins:
                return
            if self._origin is None or self.flavor == "px4":   # ArduPilot keeps the first origin
                self._origin = (msg.latitude * 1e-7, msg.longitude * 1e-7, msg.altitude * 1e-3)
                self.checker.origin_set = True
            lat, lon, alt = self._origin
            self._send(m.MAVLink_gps_global_origin_message(
                latitude=int(round(lat * 1e7)), longitude=int(round(lon * 1e7)), altitude=int(round(alt * 1000)),
                time_usec=0))
        elif t == "SET_HOME_POSITION":
            if msg.target_system == self.system_id:
                self._home = True
                self._send(m.MAVLink_home_position_message(
                    latitude=msg.latitude, longitude=msg.longitude, altitude=msg.altitude, x=msg.x, y=msg.y, z=msg.z,
                    q=list(msg.q), approach_x=0.0, approach_y=0.0, approach_z=0.0))
        elif t == "STATUSTEXT":
            self._texts.append(msg.text if isinstance(msg.text, str) else msg.text.decode("ascii", "replace"))
        elif t == "PARAM_REQUEST_LIST":
            for i, name in enumerate(sorted(self.params)):
                self._send_param(name, i)
        elif t == "PARAM_REQUEST_READ":
            names = sorted(self.params)
            pid = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode("ascii", "replace")
            pid = pid.rstrip("\x00")
            if msg.param_index >= 0 and msg.param_index < len(names):
                self._send_param(names[msg.param_index], msg.param_index)
            elif pid in self.params:
                self._send_param(pid, names.index(pid))
        elif t == "PARAM_SET":
            pid = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode("ascii", "replace")
            pid = pid.rstrip("\x00")
            if pid in self.params:
                self.params[pid] = float(msg.param_value)
                self._send_param(pid, sorted(self.params).index(pid))
        elif t in EXT_NAV_TYPES:
            self._judge(msg)

    def _send_param(self, name: str, index: int) -> None:
        m = mavlink()
        v = float(self.params[name])
        ptype = m.MAV_PARAM_TYPE_INT32 if v.is_integer() and self.flavor == "px4" else m.MAV_PARAM_TYPE_REAL32
        self._send(m.MAVLink_param_value_message(
            param_id=name.encode("ascii"), param_value=v, param_type=ptype,
            param_count=len(self.params), param_index=index))

    def _position_noise_m(self, msg: Any) -> float:
        """The position 1-sigma the EKF will use for this sample.

        ArduPilot: ``max(VISO_POS_M_NSE, cbrt(c0^2 + c6^2 + c11^2))`` (its collapse of our
        covariance, DESIGN.md rule 5); PX4 (EKF2_EV_NOISE_MD 0): ``max(EKF2_EVP_NOISE,
        sqrt(max(c0, c6)))`` horizontally.
        """
        c = list(msg.covariance if hasattr(msg, "covariance") else msg.pose_covariance)
        if self.flavor == "ardupilot":
            floor = float(self.params.get("VISO_POS_M_NSE", 0.2))
            if math.isnan(c[0]):
                return floor
            return max(floor, float(np.cbrt(c[0] ** 2 + c[6] ** 2 + c[11] ** 2)))
        floor = float(self.params.get("EKF2_EVP_NOISE", 0.1))
        if math.isnan(c[0]):
            return floor
        return max(floor, math.sqrt(max(c[0], c[6])))

    def _judge(self, msg: Any) -> None:
        t = msg.get_type()
        mavlink2 = bytes(msg.get_msgbuf()[:1]) == b"\xfd"
        v = self.checker.check(msg, mavlink2=mavlink2)
        usec = int(getattr(msg, "usec", getattr(msg, "time_usec", 0)))
        if v.accepted:
            self._accepted[t] += 1
            if t in ("VISION_POSITION_ESTIMATE", "ODOMETRY"):
                self._noise_m.append(self._position_noise_m(msg))
            if t in ("VISION_POSITION_ESTIMATE", "ODOMETRY") and self.keep_positions:
                self._positions.append(AcceptedPosition(
                    t, usec, float(msg.x), float(msg.y), float(msg.z), int(msg.reset_counter), time.monotonic()))
                if not self._said_using:
                    self._said_using = True
                    text = ("EKF3 IMU0 is using external nav data" if self.flavor == "ardupilot"
                            else "EKF2 starting vision fusion")
                    self._send(mavlink().MAVLink_statustext_message(severity=6, text=text.encode()))
        else:
            self._rejected[v.reason] += 1
            if len(self._rejections) < MAX_LISTED_REJECTIONS:
                self._rejections.append({"type": t, "time_usec": usec, "reason": v.reason})
