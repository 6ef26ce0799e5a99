"""What an autopilot's EKF accepts from an external-navigation source, as checkable rules.

One :class:`ExtNavChecker` per flavor (ArduPilot EKF3 / PX4 EKF2) judges each incoming
VISION_POSITION_ESTIMATE, VISION_SPEED_ESTIMATE, ODOMETRY and GPS_INPUT and returns a
:class:`Verdict` naming the rule a rejected message broke. The rules are DESIGN.md's
"MAVLink bridge" list plus the autopilots' receive code:

* MAVLink 2 only (covariance, reset_counter, ODOMETRY need it).
* Timestamps per stream: non-zero, strictly increasing (no repeats).
* Rate: ArduPilot's EKF3 drops samples closer than 20 ms (``writeExtNavData``); PX4's EKF2
  times external vision out after 400 ms without data and (re)starts fusing only once the
  gaps are under 200 ms. Rates are judged on the sender's ``time_usec`` (after timesync this
  is the autopilot's time base up to an offset), which also lets tests drive a simulated
  clock through 60 s of stream in a fraction of a second.
* Frames: ArduPilot ODOMETRY only with LOCAL_FRD / BODY_FRD; PX4 ODOMETRY pose in
  LOCAL_NED/ENU/FRD/FLU; estimator_type VISION/VIO (MOCAP goes to PX4's mocap topic, which
  EKF2 ignores).
* NaN rules: position finite; attitude either unknown (NaN, an all-NaN quaternion) or valid
  (a unit quaternion); never a zero or non-unit quaternion.
* Covariance layout: 21-element upper triangle, position variances at 0, 6, 11; NaN in [0]
  means "unknown"; otherwise the position block must be a covariance (non-negative,
  positive semi-definite: a variance written at the wrong index shows up as a non-PSD
  block); ArduPilot: finite c[0] with NaN attitude variances (15, 18, 20) trips
  "cnstring_nan" (PreArm internal error 0x400).
* Reset handling: a position step of more than ``max_step_m`` between consecutive samples is
  refused unless ``reset_counter`` changed; after ``step_reset_after_s`` (3 s) of refusals the
  EKF resets to the new position silently (both seen on ArduPilot SITL).
* ODOMETRY quality < 0 (failure) is not fused (VISO_QUAL_MIN / EKF2_EV_QMIN default 0).
* Origin before use: position messages are refused until SET_GPS_GLOBAL_ORIGIN arrived.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from aim_mav.mavlink._dialect import mavlink

__all__ = ["Verdict", "ExtNavChecker", "EXT_NAV_TYPES", "StreamState"]

EXT_NAV_TYPES = ("VISION_POSITION_ESTIMATE", "VISION_SPEED_ESTIMATE", "ODOMETRY", "GPS_INPUT")
_POSITION_TYPES = ("VISION_POSITION_ESTIMATE", "ODOMETRY")


@dataclass(frozen=True)
class Verdict:
    accepted: bool
    reason: str = ""


@dataclass
class StreamState:
    last_usec: int = 0
    last_accepted_usec: int = 0
    last_position: tuple[float, float, float] | None = None
    last_reset: int | None = None
    fusing: bool = False
    step_refused_since_usec: int | None = None
    n: int = 0
    dts_s: list[float] = field(default_factory=list)


def _time_of(msg: Any) -> int:
    return int(msg.usec if hasattr(msg, "usec") else msg.time_usec)


class ExtNavChecker:
    """Judge external-navigation messages as ``flavor``'s EKF would."""

    def __init__(
        self, flavor: str, *, require_origin: bool = True, max_step_m: float = 2.0,
        min_spacing_s: float = 0.020, timeout_s: float = 0.400, start_gap_s: float = 0.200,
        step_reset_after_s: float = 3.0,
    ) -> None:
        if flavor not in ("ardupilot", "px4"):
            raise ValueError(f"{flavor=} must be 'ardupilot' or 'px4'")
        self.flavor = flavor
        self.require_origin = require_origin
        self.max_step_m = max_step_m
        self.min_spacing_s = min_spacing_s
        self.timeout_s = timeout_s
        self.start_gap_s = start_gap_s
        self.step_reset_after_s = step_reset_after_s
        self.silent_resets = 0
        self.origin_set = False
        self.streams: dict[str, StreamState] = {}
        self.resets = 0

    def reset(self) -> None:
        """Forget everything (an autopilot reboot)."""
        self.origin_set = False
        self.streams.clear()

    # ----------------------------------------------------------------------------------
    def check(self, msg: Any, *, mavlink2: bool) -> Verdict:
        t = msg.get_type()
        if t not in EXT_NAV_TYPES:
            return Verdict(True)
        st = self.streams.setdefault(t, StreamState())
        v = self._rules(t, msg, st, mavlink2)
        usec = _time_of(msg)
        if usec > st.last_usec:
            st.last_usec = usec
        if v.accepted:
            if st.last_accepted_usec:
                st.dts_s.append((usec - st.last_accepted_usec) * 1e-6)
            st.last_accepted_usec = usec
            st.n += 1
            pos = self._position(t, msg)
            if pos is not None:
                st.last_position = pos
            rc = getattr(msg, "reset_counter", None)
            if rc is not None:
                if st.last_reset is not None and rc != st.last_reset:
                    self.resets += 1
                st.last_reset = rc
        return v

    @staticmethod
    def _position(t: str, msg: Any) -> tuple[float, float, float] | None:
        if t in _POSITION_TYPES:
            return (float(msg.x), float(msg.y), float(msg.z))
        return None

    def _rules(self, t: str, msg: Any, st: StreamState, mavlink2: bool) -> Verdict:
        m = mavlink()
        if not mavlink2:
            return Verdict(False, "MAVLink 1 frame (external nav needs MAVLink 2)")
        usec = _time_of(msg)
        if usec == 0:
            return Verdict(False, "zero timestamp")
        if st.last_usec and usec == st.last_usec:
            return Verdict(False, "repeated timestamp")
        if st.last_usec and usec < st.last_usec:
            return Verdict(False, "timestamp went backwards")
        if t in _POSITION_TYPES and self.require_origin and not self.origin_set:
            return Verdict(False, "position before the EKF origin is set (send SET_GPS_GLOBAL_ORIGIN)")

        # -- frames and estimator type --------------------------------------------------
        if t == "ODOMETRY":
            if self.flavor == "ardupilot":
                if (msg.frame_id, msg.child_frame_id) != (m.MAV_FRAME_LOCAL_FRD, m.MAV_FRAME_BODY_FRD):
                    return Verdict(False, f"wrong ODOMETRY frame pair ({msg.frame_id}, {msg.child_frame_id}): "
                                          "ArduPilot needs LOCAL_FRD(20)/BODY_FRD(12)")
            else:
                if msg.estimator_type == m.MAV_ESTIMATOR_TYPE_MOCAP:
                    return Verdict(False, "MOCAP estimator type: PX4 routes it to mocap_odometry, EKF2 ignores it")
                if msg.estimator_type not in (m.MAV_ESTIMATOR_TYPE_UNKNOWN, m.MAV_ESTIMATOR_TYPE_NAIVE,
                                              m.MAV_ESTIMATOR_TYPE_VISION, m.MAV_ESTIMATOR_TYPE_VIO):
                    return Verdict(False, f"estimator_type {msg.estimator_type} unsupported by PX4")
                if msg.frame_id not in (m.MAV_FRAME_LOCAL_NED, m.MAV_FRAME_LOCAL_ENU, m.MAV_FRAME_LOCAL_FRD,
                                        m.MAV_FRAME_LOCAL_FLU):
                    return Verdict(False, f"ODOMETRY frame_id {msg.frame_id} unsupported by PX4 (pose dropped)")
            if msg.quality < 0:
                return Verdict(False, "quality -1: the source reports failure")

        # -- values -----------------------------------------------------------------------
        if t in _POSITION_TYPES:
            if not all(math.isfinite(x) for x in (msg.x, msg.y, msg.z)):
                return Verdict(False, "non-finite position")
        if t == "VISION_POSITION_ESTIMATE":
            if any(math.isinf(a) for a in (msg.roll, msg.pitch, msg.yaw)):
                return Verdict(False, "infinite attitude angle")
            v = self._pose_covariance(list(msg.covariance))
            if not v.accepted:
                return v
        if t == "ODOMETRY":
            v = self._quaternion(list(msg.q))
            if not v.accepted:
                return v
            v = self._pose_covariance(list(msg.pose_covariance))
            if not v.accepted:
                return v
            vel = (msg.vx, msg.vy, msg.vz)
            n_nan = sum(math.isnan(x) for x in vel)
            if 0 < n_nan < 3 or any(math.isinf(x) for x in vel):
                return Verdict(False, "partly non-finite velocity")
        if t == "VISION_SPEED_ESTIMATE":
            if not all(math.isfinite(x) for x in (msg.x, msg.y, msg.z)):
                return Verdict(False, "non-finite velocity")
            c = list(msg.covariance)
            if not math.isnan(c[0]):
                block = np.array(c, dtype=float).reshape(3, 3)
                v = self._psd(block, "velocity")
                if not v.accepted:
                    return v
        if t == "GPS_INPUT":
            if msg.fix_type < 3:
                return Verdict(False, f"GPS_INPUT fix_type {msg.fix_type} < 3 (no 3-D fix)")
            if msg.lat == 0 and msg.lon == 0:
                return Verdict(False, "GPS_INPUT lat/lon 0,0")

        # -- rate window (sender time base) -------------------------------------------------
        dt_s = (usec - st.last_accepted_usec) * 1e-6 if st.last_accepted_usec else None
        if self.flavor == "ardupilot":
            if dt_s is not None and dt_s < self.min_spacing_s and t != "GPS_INPUT":
                return Verdict(False, f"samples closer than 20 ms ({dt_s * 1e3:.1f} ms): EKF3 drops them")
        else:
            # EKF2 times out on data *arrival*: the gap counts from the last sample received
            dt_s = (usec - st.last_usec) * 1e-6 if st.last_usec else None
            if dt_s is not None and dt_s > self.timeout_s:
                st.fusing = False
                return Verdict(False, f"gap over 400 ms ({dt_s * 1e3:.0f} ms): EKF2 external vision timed out")
            if dt_s is None or dt_s < self.start_gap_s:
                st.fusing = True
            elif not st.fusing:
                return Verdict(False, f"gap {dt_s * 1e3:.0f} ms >= 200 ms: EKF2 not (re)starting fusion")

        # -- reset handling -------------------------------------------------------------------
        if t in _POSITION_TYPES and st.last_position is not None:
            step = math.dist(st.last_position, (msg.x, msg.y, msg.z))
            if step > self.max_step_m and getattr(msg, "reset_counter", None) == st.last_reset:
                # seen on ArduPilot SITL: a 3 m step was refused for about 3 s, then the EKF
                # reset to it silently
                if st.step_refused_since_usec is None:
                    st.step_refused_since_usec = usec
                if (usec - st.step_refused_since_usec) * 1e-6 < self.step_reset_after_s:
                    return Verdict(False, f"position step of {step:.1f} m without a reset_counter change")
                self.silent_resets += 1
            st.step_refused_since_usec = None
        return Verdict(True)

    def _quaternion(self, q: list[float]) -> Verdict:
        n_nan = sum(math.isnan(x) for x in q)
        if n_nan == 4:
            return Verdict(True)  # attitude unknown: PX4 skips it, our encoder's choice
        if n_nan or any(math.isinf(x) for x in q):
            return Verdict(False, "partly NaN quaternion")
        norm = math.sqrt(sum(x * x for x in q))
        if norm == 0.0:
            return Verdict(False, "non-unit quaternion (all zeros)")
        if abs(norm - 1.0) > 1e-3:
            return Verdict(False, f"non-unit quaternion (|q| = {norm:.4f})")
        return Verdict(True)

    def _pose_covariance(self, c: list[float]) -> Verdict:
        if len(c) != 21:
            return Verdict(False, f"covariance layout: {len(c)} elements, expected 21")
        if math.isnan(c[0]):
            return Verdict(True)  # unknown: the autopilot uses its noise parameter
        if any(math.isnan(c[i]) for i in (6, 11)):
            return Verdict(False, "covariance layout: finite c[0] but NaN position variance at 6 or 11")
        if self.flavor == "ardupilot" and any(math.isnan(c[i]) for i in (15, 18, 20)):
            return Verdict(False, "cnstring_nan: finite c[0] with NaN attitude variance at 15/18/20 "
                                  "(ArduPilot PreArm internal error 0x400)")
        block = np.array([[c[0], c[1], c[2]], [c[1], c[6], c[7]], [c[2], c[7], c[11]]], dtype=float)
        return self._psd(block, "position")

    @staticmethod
    def _psd(block: np.ndarray, what: str) -> Verdict:
        if not np.all(np.isfinite(block)):
            return Verdict(False, f"covariance layout: non-finite {what} block")
        if np.any(np.diag(block) < 0):
            return Verdict(False, f"covariance layout: negative {what} variance")
        sym = 0.5 * (block + block.T)
        if np.linalg.eigvalsh(sym).min() < -1e-6 * max(1e-12, float(np.abs(sym).max())):
            return Verdict(False, f"covariance layout: {what} block not positive semi-definite "
                                  "(variances not at indices 0, 6, 11?)")
        return Verdict(True)

    def rates_hz(self) -> dict[str, float]:
        """Median message rate per stream (1 / median dt of accepted samples)."""
        out = {}
        for t, st in self.streams.items():
            if st.dts_s:
                out[t] = float(1.0 / np.median(st.dts_s))
        return out
