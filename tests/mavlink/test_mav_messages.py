"""Encoders: Estimate -> MAVLink messages, the fields each autopilot reads."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aim_mav.mavlink import messages as mm
from aim_mav.mavlink._dialect import mavlink, new_mav
from aim_mav.mavlink.frames import cov_enu_to_ned
from aim_mav.records import Estimate


def _estimate(**kw) -> Estimate:
    cov = np.diag([0.04, 0.09, 0.16, 0.01, 0.02, 0.03])
    cov[0, 1] = cov[1, 0] = 0.01
    base = dict(t_s=1.0, position_m=(1.0, 2.0, 3.0), velocity_m_s=(0.5, -0.25, 0.1), covariance=cov,
                motion="horizontal", los=True, quality=0.87)
    base.update(kw)
    return Estimate(**base)


def _roundtrip(msg):
    mav = new_mav(1, 197)
    buf = msg.pack(mav)
    assert buf[0] == 0xFD  # MAVLink 2
    return new_mav(255, 0).parse_buffer(buf)[0]


def test_upper_triangle_indices():
    assert [mm.upper_triangle_index(i, i) for i in range(6)] == [0, 6, 11, 15, 18, 20]
    assert mm.upper_triangle_index(0, 1) == 1 and mm.upper_triangle_index(1, 2) == 7
    with pytest.raises(ValueError, match="must satisfy"):
        mm.upper_triangle_index(2, 1)


def test_vision_position_estimate_fields():
    e = _estimate()
    got = _roundtrip(mm.vision_position_estimate(e, time_usec=123456, reset_counter=3))
    assert got.get_type() == "VISION_POSITION_ESTIMATE"
    assert (got.x, got.y, got.z) == pytest.approx((2.0, 1.0, -3.0))  # NED
    assert all(math.isnan(a) for a in (got.roll, got.pitch, got.yaw))  # attitude unknown -> NaN
    c = got.covariance
    ned = cov_enu_to_ned(e.covariance[:3, :3])
    assert (c[0], c[6], c[11]) == pytest.approx((ned[0, 0], ned[1, 1], ned[2, 2]), rel=1e-6)  # 0.09, 0.04, 0.16
    assert c[0] == pytest.approx(0.09) and c[6] == pytest.approx(0.04)
    assert c[1] == pytest.approx(0.01)  # the filter's cross term, carried over
    for i in (15, 18, 20):  # large, finite (cnstring_nan otherwise)
        assert math.isfinite(c[i]) and c[i] >= 1e3
    assert got.usec == 123456 and got.reset_counter == 3


def test_unknown_covariance_is_nan_in_first_element():
    e = _estimate(covariance=np.full((6, 6), np.nan))
    c = mm.pose_covariance_21(e)
    assert math.isnan(c[0]) and all(math.isfinite(x) for x in c[1:])


def test_vision_speed_estimate():
    e = _estimate()
    got = _roundtrip(mm.vision_speed_estimate(e, time_usec=5, reset_counter=0))
    assert (got.x, got.y, got.z) == pytest.approx((-0.25, 0.5, -0.1))
    assert got.covariance[0] == pytest.approx(0.02) and got.covariance[4] == pytest.approx(0.01)


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_odometry_frames_estimator_quality(flavor):
    m = mavlink()
    got = _roundtrip(mm.odometry(_estimate(), time_usec=10, reset_counter=260, flavor=flavor))
    if flavor == "ardupilot":
        assert (got.frame_id, got.child_frame_id) == (m.MAV_FRAME_LOCAL_FRD, m.MAV_FRAME_BODY_FRD)
        assert all(math.isnan(v) for v in (got.vx, got.vy, got.vz))  # body velocity needs attitude
    else:
        assert (got.frame_id, got.child_frame_id) == (m.MAV_FRAME_LOCAL_NED, m.MAV_FRAME_LOCAL_NED)
        assert (got.vx, got.vy, got.vz) == pytest.approx((-0.25, 0.5, -0.1))
    assert got.estimator_type == m.MAV_ESTIMATOR_TYPE_VISION
    assert all(math.isnan(q) for q in got.q)   # unknown attitude: all NaN, never zeros
    assert got.quality == 87
    assert got.reset_counter == 260 % 256


def test_quality_failure_is_minus_one():
    assert mm.odometry_quality(_estimate(status="lost")) == -1
    assert mm.odometry_quality(_estimate(quality=float("nan"))) == -1
    assert mm.odometry_quality(_estimate(quality=1.7)) == 100


def test_gps_input(origin):
    e = _estimate(position_m=(0.0, 111.195, 2.0))
    got = _roundtrip(mm.gps_input(e, time_usec=1, origin=origin, unix_time_s=1_700_000_000.0))
    assert got.fix_type == 3
    assert got.lat * 1e-7 - origin.lat_deg == pytest.approx(1e-3, rel=0.01)
    assert got.alt == pytest.approx(origin.alt_m + 2.0, abs=0.01)
    # 1700000000 UNIX = GPS week 2288 (2023-11-14)
    assert got.time_week == 2288
    assert got.horiz_accuracy == pytest.approx(math.hypot(0.2, 0.3))


def test_adsb_vehicle_stable_icao_and_flags(origin):
    m = mavlink()
    a = _roundtrip(mm.adsb_vehicle(_estimate(track_id=3), origin=origin))
    b = _roundtrip(mm.adsb_vehicle(_estimate(track_id=3, position_m=(9.0, 9.0, 1.0)), origin=origin))
    c = _roundtrip(mm.adsb_vehicle(_estimate(track_id=4), origin=origin))
    assert a.ICAO_address == b.ICAO_address != c.ICAO_address
    assert a.flags & m.ADSB_FLAGS_VALID_COORDS and a.flags & m.ADSB_FLAGS_VALID_HEADING
    assert a.altitude == pytest.approx((origin.alt_m + 3.0) * 1000, abs=10)
    # heading of velocity (east 0.5, north -0.25): atan2(0.5, -0.25) = 116.57 deg
    assert a.heading == pytest.approx(11657, abs=2)


def test_encode_estimate_defaults_per_flavor(origin):
    e = _estimate()
    assert [x.get_type() for x in mm.encode_estimate(e, time_usec=1, reset_counter=0, flavor="ardupilot")] == [
        "VISION_POSITION_ESTIMATE", "VISION_SPEED_ESTIMATE"]
    assert [x.get_type() for x in mm.encode_estimate(e, time_usec=1, reset_counter=0, flavor="px4")] == ["ODOMETRY"]
    with pytest.raises(ValueError, match="GPS_INPUT needs a geodetic origin"):
        mm.encode_estimate(e, time_usec=1, reset_counter=0, flavor="px4", messages=["gps_input"])
    with pytest.raises(ValueError, match="flavor="):
        mm.encode_estimate(e, time_usec=1, reset_counter=0, flavor="inav")  # type: ignore[arg-type]
