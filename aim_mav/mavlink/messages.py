"""Encoders: one :class:`~aim_mav.records.Estimate` -> the MAVLink messages an EKF accepts.

What each autopilot accepts (DESIGN.md, "MAVLink bridge", rules 4-7):

* VISION_POSITION_ESTIMATE: NED position about the EKF origin; roll/pitch/yaw NaN (we do
  not measure attitude); ``covariance`` is the 21-element row-major upper triangle of the
  6x6 pose covariance [x, y, z, roll, pitch, yaw], so the position variances sit at indices
  0, 6 and 11 and the attitude variances at 15, 18 and 20. Attitude is unknown, so those
  three are *large and finite* (:data:`ATTITUDE_UNKNOWN_VARIANCE_RAD2`): ArduPilot SITL
  raised "PreArm: Internal errors 0x400 ... cnstring_nan" for a finite c[0] with NaN there.
  ArduPilot collapses the position block to ``cbrt(c0^2 + c6^2 + c11^2)`` (floored at
  VISO_POS_M_NSE); PX4 copies c0, c6, c11 as the position variances.
* VISION_SPEED_ESTIMATE: NED velocity, 3x3 row-major covariance (9 elements).
* ODOMETRY: ArduPilot only takes ``frame_id = MAV_FRAME_LOCAL_FRD`` with
  ``child_frame_id = MAV_FRAME_BODY_FRD``; its velocity is in the *body* frame, which needs
  an attitude we do not have, so velocity is NaN there (send VISION_SPEED_ESTIMATE for
  velocity). PX4 takes ``LOCAL_NED``/``LOCAL_NED`` (velocity in NED, fine without attitude).
  The quaternion is all-NaN (unknown; PX4 skips a non-finite q), never zeros or non-unit.
  ``estimator_type`` is VISION (PX4's EKF2 ignores MOCAP), ``quality`` 0-100, -1 on failure.
* GPS_INPUT, for autopilots set up for a MAVLink GPS (ArduPilot GPS1_TYPE 14).
* ADSB_VEHICLE for QGroundControl (a drone without an autopilot link still shows up).

Covariances come from the filter: ``C_ned = P C_enu P^T`` (:func:`aim_mav.mavlink.frames.cov_enu_to_ned`);
a non-finite or non-symmetric filter covariance is sent as "unknown" (NaN in element 0).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np

from aim_mav.config import GeodeticOrigin
from aim_mav.mavlink._dialect import mavlink
from aim_mav.mavlink.frames import cov_enu_to_ned, enu_to_geodetic, enu_to_ned
from aim_mav.records import Estimate

__all__ = [
    "Flavor",
    "MessageKind",
    "FLAVORS",
    "DEFAULT_MESSAGES",
    "ATTITUDE_UNKNOWN_VARIANCE_RAD2",
    "POSE_COV_INDEX",
    "pose_covariance_21",
    "velocity_covariance_9",
    "velocity_covariance_21",
    "odometry_quality",
    "vision_position_estimate",
    "vision_speed_estimate",
    "odometry",
    "gps_input",
    "adsb_vehicle",
    "icao_address",
    "statustext",
    "encode_estimate",
    "upper_triangle_index",
]

Flavor = Literal["ardupilot", "px4"]
FLAVORS: tuple[Flavor, ...] = ("ardupilot", "px4")
MessageKind = Literal["vision_position", "vision_speed", "odometry", "gps_input"]
MESSAGE_KINDS: tuple[MessageKind, ...] = ("vision_position", "vision_speed", "odometry", "gps_input")

#: What each flavor gets by default: ArduPilot's verified path (DESIGN.md: VISION_POSITION_
#: ESTIMATE + VISION_SPEED_ESTIMATE with EK3_SRC1_*), PX4's EKF2 external vision (ODOMETRY).
DEFAULT_MESSAGES: dict[str, tuple[MessageKind, ...]] = {
    "ardupilot": ("vision_position", "vision_speed"),
    "px4": ("odometry",),
}

#: Variance sent for roll, pitch and yaw when we do not measure attitude: (pi rad)^2 * 1e3,
#: i.e. "anything", but finite (see the cnstring_nan note above).
ATTITUDE_UNKNOWN_VARIANCE_RAD2 = 1.0e4
#: Same idea for the angular rates in ODOMETRY's velocity covariance.
RATE_UNKNOWN_VARIANCE_RAD2_S2 = 1.0e4

GPS_EPOCH_UNIX_S = 315964800  # 1980-01-06T00:00:00Z
GPS_LEAP_S = 18               # GPS - UTC since 2017


def upper_triangle_index(row: int, col: int, n: int = 6) -> int:
    """Index of element (row, col), row <= col, in a row-major upper triangle of an n x n matrix.

    index = row*n - row*(row-1)/2 + (col - row); so (0,0)->0, (1,1)->6, (2,2)->11,
    (3,3)->15, (4,4)->18, (5,5)->20 for n = 6.
    """
    if not (0 <= row <= col < n):
        raise ValueError(f"({row=}, {col=}) must satisfy 0 <= row <= col < {n=}")
    return row * n - row * (row - 1) // 2 + (col - row)


POSE_COV_INDEX = {"x": 0, "y": 6, "z": 11, "roll": 15, "pitch": 18, "yaw": 20}


def _finite_cov(c: np.ndarray) -> bool:
    """6x6, finite and symmetric (np.allclose(c, c.T, atol=1e-9, rtol=1e-6), at a tenth of its cost)."""
    if c.shape != (6, 6) or not np.isfinite(c).all():
        return False
    return bool((np.abs(c - c.T) <= 1e-9 + 1e-6 * np.abs(c.T)).all())


def _triangle(block3: np.ndarray | None, tail_variance: float) -> list[float]:
    """21-element upper triangle of diag-blocked [[block3, 0], [0, tail*I]]; NaN c[0] if unknown."""
    out = [0.0] * 21
    for r in range(3, 6):
        out[upper_triangle_index(r, r)] = tail_variance
    if block3 is None:
        out[0] = math.nan  # MAVLink: "If unknown, assign NaN value to first element"
        return out
    for r in range(3):
        for c in range(r, 3):
            out[upper_triangle_index(r, c)] = float(block3[r, c])
    return out


def pose_covariance_21(e: Estimate, attitude_variance_rad2: float = ATTITUDE_UNKNOWN_VARIANCE_RAD2) -> list[float]:
    """Pose covariance for VISION_POSITION_ESTIMATE / ODOMETRY: NED position block at 0,6,11."""
    c = np.asarray(e.covariance, dtype=float)
    block = cov_enu_to_ned(c[:3, :3]) if _finite_cov(c) else None
    return _triangle(block, attitude_variance_rad2)


def velocity_covariance_9(e: Estimate) -> list[float]:
    """VISION_SPEED_ESTIMATE covariance: full 3x3 NED velocity block, row-major."""
    c = np.asarray(e.covariance, dtype=float)
    if not _finite_cov(c):
        return [math.nan] + [0.0] * 8
    return [float(x) for x in cov_enu_to_ned(c[3:, 3:]).ravel()]


def velocity_covariance_21(e: Estimate) -> list[float]:
    """ODOMETRY velocity covariance (NED velocity block at 0, 6, 11; rates large and finite)."""
    c = np.asarray(e.covariance, dtype=float)
    block = cov_enu_to_ned(c[3:, 3:]) if _finite_cov(c) else None
    return _triangle(block, RATE_UNKNOWN_VARIANCE_RAD2_S2)


def odometry_quality(e: Estimate) -> int:
    """ODOMETRY quality: round(100 * quality) in 0..100; -1 on failure (lost or non-finite)."""
    if e.status == "lost" or not math.isfinite(e.quality):
        return -1
    return int(min(100, max(0, round(100.0 * e.quality))))


def _ned(e: Estimate) -> tuple[np.ndarray, np.ndarray]:
    return enu_to_ned(e.position_m), enu_to_ned(e.velocity_m_s)


def vision_position_estimate(e: Estimate, *, time_usec: int, reset_counter: int) -> Any:
    """VISION_POSITION_ESTIMATE (#102): NED position, NaN attitude, pose covariance."""
    p, _ = _ned(e)
    nan = math.nan
    return mavlink().MAVLink_vision_position_estimate_message(
        usec=int(time_usec), x=float(p[0]), y=float(p[1]), z=float(p[2]),
        roll=nan, pitch=nan, yaw=nan,
        covariance=pose_covariance_21(e), reset_counter=int(reset_counter) % 256,
    )


def vision_speed_estimate(e: Estimate, *, time_usec: int, reset_counter: int) -> Any:
    """VISION_SPEED_ESTIMATE (#103): NED velocity and its 3x3 covariance."""
    _, v = _ned(e)
    return mavlink().MAVLink_vision_speed_estimate_message(
        usec=int(time_usec), x=float(v[0]), y=float(v[1]), z=float(v[2]),
        covariance=velocity_covariance_9(e), reset_counter=int(reset_counter) % 256,
    )


def odometry(e: Estimate, *, time_usec: int, reset_counter: int, flavor: Flavor) -> Any:
    """ODOMETRY (#331), in the frame pair the flavor accepts (see the module docstring)."""
    m = mavlink()
    p, v = _ned(e)
    nan = math.nan
    if flavor == "ardupilot":
        frame, child = m.MAV_FRAME_LOCAL_FRD, m.MAV_FRAME_BODY_FRD
        vel = (nan, nan, nan)  # body-frame velocity needs the attitude we do not measure
        vcov = [nan] + [0.0] * 20
    elif flavor == "px4":
        frame, child = m.MAV_FRAME_LOCAL_NED, m.MAV_FRAME_LOCAL_NED
        vel = (float(v[0]), float(v[1]), float(v[2]))
        vcov = velocity_covariance_21(e)
    else:
        raise ValueError(f"{flavor=} must be one of {FLAVORS}")
    return m.MAVLink_odometry_message(
        time_usec=int(time_usec), frame_id=frame, child_frame_id=child,
        x=float(p[0]), y=float(p[1]), z=float(p[2]), q=[nan, nan, nan, nan],
        vx=vel[0], vy=vel[1], vz=vel[2], rollspeed=nan, pitchspeed=nan, yawspeed=nan,
        pose_covariance=pose_covariance_21(e), velocity_covariance=vcov,
        reset_counter=int(reset_counter) % 256, estimator_type=m.MAV_ESTIMATOR_TYPE_VISION,
        quality=odometry_quality(e),
    )


def gps_input(e: Estimate, *, time_usec: int, origin: GeodeticOrigin, unix_time_s: float, gps_id: int = 0) -> Any:
    """GPS_INPUT (#232): the estimate as a 3-D fix about ``origin``.

    GPS week and time-of-week from ``unix_time_s`` (GPS = UTC + 18 s); accuracies are the
    1-sigma of the filter (horizontal: sqrt(sigma_x^2 + sigma_y^2)); DOPs are reported as 1.0.
    """
    m = mavlink()
    lat, lon, alt = enu_to_geodetic(e.position_m, origin)
    _, v = _ned(e)
    sx, sy, sz = e.sigma_m
    c = np.asarray(e.covariance, dtype=float)
    sv = float(np.sqrt(max(0.0, np.trace(c[3:, 3:])))) if _finite_cov(c) else 1.0
    gps_s = unix_time_s - GPS_EPOCH_UNIX_S + GPS_LEAP_S
    week = int(gps_s // (7 * 86400))
    tow_ms = int(round((gps_s - week * 7 * 86400) * 1000.0))
    return m.MAVLink_gps_input_message(
        time_usec=int(time_usec), gps_id=gps_id, ignore_flags=0,
        time_week_ms=tow_ms, time_week=week, fix_type=3,
        lat=int(round(lat * 1e7)), lon=int(round(lon * 1e7)), alt=float(alt),
        hdop=1.0, vdop=1.0, vn=float(v[0]), ve=float(v[1]), vd=float(v[2]),
        speed_accuracy=sv, horiz_accuracy=float(math.hypot(sx, sy)), vert_accuracy=float(sz),
        satellites_visible=12, yaw=0,
    )


def icao_address(track_id: int, base: int = 0xA1E000) -> int:
    """Stable 24-bit ICAO address per track: ``base + track_id`` (mod 2^24)."""
    return (int(base) + int(track_id)) & 0xFFFFFF


def adsb_vehicle(e: Estimate, *, origin: GeodeticOrigin, icao_base: int = 0xA1E000, tslc_s: int = 0) -> Any:
    """ADSB_VEHICLE (#246) for QGroundControl: VALID_COORDS|ALTITUDE|VELOCITY|CALLSIGN (+HEADING when moving)."""
    m = mavlink()
    lat, lon, alt = enu_to_geodetic(e.position_m, origin)
    ve, vn, vu = (float(x) for x in e.velocity_m_s)
    speed = math.hypot(ve, vn)
    flags = (m.ADSB_FLAGS_VALID_COORDS | m.ADSB_FLAGS_VALID_ALTITUDE | m.ADSB_FLAGS_VALID_VELOCITY
             | m.ADSB_FLAGS_VALID_CALLSIGN)
    heading_cdeg = 0
    if speed > 0.2 and math.isfinite(speed):
        flags |= m.ADSB_FLAGS_VALID_HEADING
        heading_cdeg = int(round(math.degrees(math.atan2(ve, vn)) % 360.0 * 100)) % 36000
    callsign = f"AIM{e.track_id % 100000:05d}"[:8].encode("ascii")
    return m.MAVLink_adsb_vehicle_message(
        ICAO_address=icao_address(e.track_id, icao_base), lat=int(round(lat * 1e7)), lon=int(round(lon * 1e7)),
        altitude_type=m.ADSB_ALTITUDE_TYPE_GEOMETRIC, altitude=int(round(alt * 1000.0)),
        heading=heading_cdeg, hor_velocity=int(min(65535, round(speed * 100.0))) if math.isfinite(speed) else 0,
        ver_velocity=int(max(-32768, min(32767, round(vu * 100.0)))) if math.isfinite(vu) else 0,
        callsign=callsign, emitter_type=m.ADSB_EMITTER_TYPE_UAV, tslc=int(tslc_s), flags=flags, squawk=0,
    )


def statustext(text: str, *, severity: int | None = None) -> Any:
    """STATUSTEXT (#253), text cut to the 50 bytes of the field."""
    m = mavlink()
    sev = m.MAV_SEVERITY_INFO if severity is None else severity
    return m.MAVLink_statustext_message(severity=sev, text=text.encode("ascii", "replace")[:50])


def encode_estimate(
    e: Estimate, *, time_usec: int, reset_counter: int, flavor: Flavor,
    messages: Sequence[MessageKind] | None = None, origin: GeodeticOrigin | None = None,
    unix_time_s: float | None = None,
) -> list[Any]:
    """All external-navigation messages for one estimate, sharing one ``time_usec``."""
    if flavor not in FLAVORS:
        raise ValueError(f"{flavor=} must be one of {FLAVORS}")
    kinds = DEFAULT_MESSAGES[flavor] if messages is None else tuple(messages)
    out = []
    for k in kinds:
        if k == "vision_position":
            out.append(vision_position_estimate(e, time_usec=time_usec, reset_counter=reset_counter))
        elif k == "vision_speed":
            out.append(vision_speed_estimate(e, time_usec=time_usec, reset_counter=reset_counter))
        elif k == "odometry":
            out.append(odometry(e, time_usec=time_usec, reset_counter=reset_counter, flavor=flavor))
        elif k == "gps_input":
            if origin is None:
                raise ValueError("GPS_INPUT needs a geodetic origin")
            import time as _time

            out.append(gps_input(e, time_usec=time_usec, origin=origin,
                                 unix_time_s=_time.time() if unix_time_s is None else unix_time_s))
        else:
            raise ValueError(f"message kind {k!r} must be one of {MESSAGE_KINDS}")
    return out
