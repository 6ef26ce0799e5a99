"""Shared SITL harness: start the binary, run a Bridge, collect what the autopilot says."""

from __future__ import annotations

import math
import os
import subprocess
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from aim_mav.config import GeodeticOrigin
from aim_mav.mavlink._dialect import mavlink
from aim_mav.mavlink.bridge import Bridge
from aim_mav.mavlink.frames import enu_to_ned, geodetic_to_enu
from aim_mav.records import Estimate

REPO = Path(__file__).resolve().parents[1]
HOME = GeodeticOrigin(lat_deg=-35.363262, lon_deg=149.165237, alt_m=584.0)  # ArduPilot's CMAC test field


@dataclass
class Seen:
    """What the autopilot reported, filled by the bridge's on_message callback."""

    lock: threading.Lock = field(default_factory=threading.Lock)
    ekf_flags: deque = field(default_factory=lambda: deque(maxlen=50))
    texts: list = field(default_factory=list)
    local: deque = field(default_factory=lambda: deque(maxlen=200))     # (mono_s, n, e, d)
    truth_enu: tuple[float, float, float] | None = None

    def on_message(self, _url: str, msg: Any) -> None:
        t = msg.get_type()
        with self.lock:
            if t == "EKF_STATUS_REPORT":
                self.ekf_flags.append(msg.flags)
            elif t == "ESTIMATOR_STATUS":
                self.ekf_flags.append(msg.flags)
            elif t == "STATUSTEXT":
                self.texts.append(msg.text if isinstance(msg.text, str) else msg.text.decode("ascii", "replace"))
            elif t == "LOCAL_POSITION_NED":
                self.local.append((time.monotonic(), msg.x, msg.y, msg.z))
            elif t == "SIMSTATE":
                self.truth_enu = geodetic_to_enu(msg.lat * 1e-7, msg.lng * 1e-7, HOME.alt_m, HOME)
            elif t == "HIL_STATE_QUATERNION":
                self.truth_enu = geodetic_to_enu(msg.lat * 1e-7, msg.lon * 1e-7, msg.alt * 1e-3, HOME)


def start(cmd: list[str], cwd: Path, env: dict[str, str] | None = None) -> subprocess.Popen:
    log = open(cwd / "sitl.log", "wb")
    return subprocess.Popen(cmd, cwd=cwd, stdout=log, stderr=subprocess.STDOUT, env={**os.environ, **(env or {})})


def stop(proc: subprocess.Popen) -> None:
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=5)


def request_interval(bridge: Bridge, msg_id: int, rate_hz: float, target: int = 1) -> None:
    m = mavlink()
    bridge.send_message(m.MAVLink_command_long_message(
        target, 1, m.MAV_CMD_SET_MESSAGE_INTERVAL, 0, float(msg_id), 1e6 / rate_hz, 0, 0, 0, 0, 0))


def stream_truth(bridge: Bridge, seen: Seen, rng: np.random.Generator, *, duration_s: float, sigma_m: float = 0.03,
                 sent: deque | None = None) -> None:
    """Publish SITL truth + noise at 30 Hz of wall time for ``duration_s``.

    Velocity is the finite difference of the (noise-free) truth over the last ~0.3 s.
    """
    t0 = time.monotonic()
    next_t = t0
    cov = np.diag([sigma_m**2] * 3 + [0.1**2] * 3)
    history: deque = deque(maxlen=10)
    while time.monotonic() - t0 < duration_s:
        with seen.lock:
            truth = np.array(seen.truth_enu or (0.0, 0.0, 0.0))
        now = time.monotonic()
        history.append((now, truth))
        (ta, pa), (tb, pb) = history[0], history[-1]
        vel = (pb - pa) / (tb - ta) if tb > ta else np.zeros(3)
        p = truth + rng.normal(0.0, sigma_m, 3)
        e = Estimate(t_s=now - t0, position_m=tuple(float(x) for x in p), velocity_m_s=tuple(float(x) for x in vel),
                     covariance=cov, motion="hover", los=True, quality=0.9)
        r = bridge.publish(e)
        if r.sent and sent is not None:
            sent.append((now, *enu_to_ned(e.position_m)))
        next_t += 1 / 30
        time.sleep(max(0.0, next_t - time.monotonic()))


def position_error_m(seen: Seen, sent: deque, window_s: float = 5.0) -> float:
    """Max horizontal distance between LOCAL_POSITION_NED and the position we sent closest in time."""
    with seen.lock:
        local = list(seen.local)
    s = np.array(list(sent))
    if not local or not len(s):
        return math.inf
    t_end = local[-1][0]
    errs = []
    for t, n, e, _d in local:
        if t < t_end - window_s:
            continue
        i = int(np.argmin(np.abs(s[:, 0] - t)))
        errs.append(math.hypot(n - s[i, 1], e - s[i, 2]))
    return max(errs) if errs else math.inf
