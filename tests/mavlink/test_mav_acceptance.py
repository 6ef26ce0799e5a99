"""The mock autopilot's acceptance rules, over a real loopback link, for both flavors.

Each fault the issue lists is sent by hand (RawSender) after a stream of good messages and
must be rejected with the right reason; a 60 s stream from the Bridge must be accepted 100 %.

Time base: the 60 s stream is driven on a SimulatedClock (``stream_estimates`` sets the
bridge clock to each estimate's t_s), so the mock sees 60 s of timestamps at 30 Hz while the
test takes about a second of wall time; the mock judges rates on those timestamps.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from aim_mav.mavlink._dialect import mavlink
from aim_mav.mavlink.acceptance import ExtNavChecker
from aim_mav.mavlink.bridge import Bridge
from aim_mav.mavlink.clock import SimulatedClock
from aim_mav.mavlink.mock import MockAutopilot
from aim_mav.mavlink.stream import stream_estimates

from .mavwire import RawSender

NAN = math.nan
COV_OK = [0.01, 0, 0, 0, 0, 0, 0.01, 0, 0, 0, 0, 0.04, 0, 0, 0, 1e4, 0, 0, 1e4, 0, 1e4]


def _wait_counts(ap: MockAutopilot, n: int, timeout_s: float = 3.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        r = ap.report()
        if r.n_accepted + r.n_rejected >= n:
            return r
        time.sleep(0.01)
    return ap.report()


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_mock_accepts_all_of_a_60_s_stream(flavor, origin, estimates):
    with MockAutopilot("udpin:127.0.0.1:0", flavor=flavor) as ap:
        with Bridge([ap.connect_url], flavor=flavor, origin=origin, clock=SimulatedClock()) as br:
            assert br.wait_ready(3.0)
            s = stream_estimates(br, estimates(rate_hz=30.0))
            n_msgs = s.n_sent * (2 if flavor == "ardupilot" else 1)
            r = _wait_counts(ap, n_msgs)
            time.sleep(0.05)
            events = br.status().events
    assert s.duration_s == pytest.approx(60.0, abs=0.1)
    assert s.n_sent == s.n_estimates == 1800
    assert r.n_rejected == 0, r.rejected
    assert r.n_accepted == n_msgs
    assert r.acceptance == 1.0
    for rate in r.rates_hz.values():
        assert 29.5 < rate < 30.5
    assert "aim-mav: track 1 acquired" in r.statustexts
    said = "EKF3 IMU0 is using external nav data" if flavor == "ardupilot" else "EKF2 starting vision fusion"
    assert f"autopilot: {said}" in events
    assert r.origin == pytest.approx((origin.lat_deg, origin.lon_deg, origin.alt_m), abs=1e-6)
    assert r.home_set and r.peer_mav_types == (mavlink().MAV_TYPE_ONBOARD_CONTROLLER,)


def _vpe(usec, x=1.0, y=2.0, z=-1.0, cov=None, rc=0):
    return mavlink().MAVLink_vision_position_estimate_message(usec, x, y, z, NAN, NAN, NAN, cov or COV_OK, rc)


def _odom(usec, *, frame=None, child=None, q=(NAN, NAN, NAN, NAN), est=None, x=1.0, quality=90, rc=0):
    m = mavlink()
    return m.MAVLink_odometry_message(
        usec, m.MAV_FRAME_LOCAL_FRD if frame is None else frame, m.MAV_FRAME_BODY_FRD if child is None else child,
        x, 2.0, -1.0, list(q), NAN, NAN, NAN, NAN, NAN, NAN, COV_OK, [NAN] + [0.0] * 20, rc,
        m.MAV_ESTIMATOR_TYPE_VISION if est is None else est, quality)


def _faults(flavor):
    """(name, list of messages after a good one at t=1.000 s, expected reason fragment)."""
    m = mavlink()
    t0 = 1_000_000
    common = [
        ("zero timestamp", [_vpe(0)], "zero timestamp"),
        ("repeated timestamp", [_vpe(t0)], "repeated timestamp"),
        ("backwards", [_vpe(t0 - 50_000)], "timestamp went backwards"),
        ("non-unit quaternion", [_odom(t0 + 40_000, q=(0.9, 0.1, 0.1, 0.1),
                                       frame=m.MAV_FRAME_LOCAL_NED if flavor == "px4" else None,
                                       child=m.MAV_FRAME_LOCAL_NED if flavor == "px4" else None)],
         "non-unit quaternion"),
        ("zero quaternion", [_odom(t0 + 40_000, q=(0, 0, 0, 0),
                                   frame=m.MAV_FRAME_LOCAL_NED if flavor == "px4" else None)], "non-unit quaternion"),
        ("NaN position", [_vpe(t0 + 40_000, x=NAN)], "non-finite position"),
        ("covariance not at 0/6/11", [_vpe(t0 + 40_000, cov=[0.01, 0.5, 0.5] + [0.0] * 12 + [1e4, 0, 0, 1e4, 0, 1e4])],
         "covariance layout"),
        ("jump without reset", [_vpe(t0 + 40_000, x=9.0)], "without a reset_counter change"),
        ("MAVLink 1", [("v1", _vpe(t0 + 40_000))], "MAVLink 1 frame"),
    ]
    if flavor == "ardupilot":
        return common + [
            ("closer than 20 ms", [_vpe(t0 + 15_000)], "samples closer than 20 ms"),
            ("wrong ODOMETRY frame pair", [_odom(t0 + 40_000, frame=m.MAV_FRAME_LOCAL_NED, child=m.MAV_FRAME_LOCAL_NED)],
             "wrong ODOMETRY frame pair"),
            ("cnstring_nan", [_vpe(t0 + 40_000, cov=COV_OK[:15] + [NAN, 0, 0, NAN, 0, NAN])], "cnstring_nan"),
        ]
    return common + [
        ("gap over 400 ms", [_vpe(t0 + 450_000)], "gap over 400 ms"),
        ("MOCAP estimator type", [_odom(t0 + 40_000, frame=m.MAV_FRAME_LOCAL_NED, child=m.MAV_FRAME_LOCAL_NED,
                                        est=m.MAV_ESTIMATOR_TYPE_MOCAP)], "MOCAP estimator type"),
        ("quality -1", [_odom(t0 + 40_000, frame=m.MAV_FRAME_LOCAL_NED, quality=-1)], "quality -1"),
    ]


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_mock_rejects_each_fault_with_its_reason(flavor):
    faults = _faults(flavor)
    for name, msgs, reason in faults:
        with MockAutopilot("udpin:127.0.0.1:0", flavor=flavor) as ap:
            s = RawSender(ap.connect_url)
            try:
                s.hello()
                s.send(_vpe(1_000_000))  # a good sample first (and one ODOMETRY stream start)
                s.send(_odom(1_000_000, frame=mavlink().MAV_FRAME_LOCAL_NED if flavor == "px4" else None))
                for msg in msgs:
                    if isinstance(msg, tuple):
                        s.send(msg[1], mavlink1=True)
                    else:
                        s.send(msg)
                r = _wait_counts(ap, 2 + len(msgs))
            finally:
                s.close()
        assert r.n_accepted == 2, (name, r.rejected)
        assert r.n_rejected == len(msgs), (name, r.rejected)
        assert any(reason in k for k in r.rejected), (name, r.rejected)


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_position_before_origin_is_rejected(flavor):
    with MockAutopilot("udpin:127.0.0.1:0", flavor=flavor) as ap:
        s = RawSender(ap.connect_url)
        try:
            s.hello(origin=None)
            s.send(_vpe(1_000_000))
            r = _wait_counts(ap, 1)
        finally:
            s.close()
    assert r.n_rejected == 1 and "position before the EKF origin is set" in next(iter(r.rejected))


def test_px4_restarts_fusion_only_with_gaps_under_200_ms():
    c = ExtNavChecker("px4", require_origin=False)
    t = 1_000_000
    assert c.check(_vpe(t), mavlink2=True).accepted
    assert not c.check(_vpe(t + 500_000), mavlink2=True).accepted       # > 400 ms: timed out
    v = c.check(_vpe(t + 800_000), mavlink2=True)                       # 300 ms: not restarting
    assert not v.accepted and "not (re)starting" in v.reason
    assert c.check(_vpe(t + 900_000), mavlink2=True).accepted           # 100 ms: fusing again
    assert c.check(_vpe(t + 1_200_000), mavlink2=True).accepted         # 300 ms while fusing: still ok


def test_reset_counter_change_allows_a_jump():
    c = ExtNavChecker("ardupilot", require_origin=False)
    assert c.check(_vpe(1_000_000, x=0.0), mavlink2=True).accepted
    assert not c.check(_vpe(1_040_000, x=5.0), mavlink2=True).accepted
    assert c.check(_vpe(1_080_000, x=5.0, rc=1), mavlink2=True).accepted
    assert c.resets == 1


def test_checker_bad_flavor():
    with pytest.raises(ValueError, match="must be 'ardupilot' or 'px4'"):
        ExtNavChecker("inav")


def test_unit_quaternion_and_nan_angles_accepted():
    c = ExtNavChecker("px4", require_origin=False)
    m = mavlink()
    q = np.array([0.9, 0.1, 0.1, 0.1])
    q /= np.linalg.norm(q)
    assert c.check(_odom(1_000_000, q=tuple(q), frame=m.MAV_FRAME_LOCAL_NED), mavlink2=True).accepted


def test_refused_step_is_accepted_after_3_s_like_ardupilot():
    c = ExtNavChecker("ardupilot", require_origin=False)
    t = 1_000_000
    assert c.check(_vpe(t, x=0.0), mavlink2=True).accepted
    verdicts = [c.check(_vpe(t + k * 33_000, x=3.0), mavlink2=True).accepted for k in range(1, 100)]
    first_ok = verdicts.index(True)
    assert not any(verdicts[:first_ok]) and all(verdicts[first_ok:])
    assert 3.0 <= (first_ok) * 0.033 <= 3.1 and c.silent_resets == 1


def test_report_noise_and_rate_window(origin, estimates):
    with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot") as ap:
        with Bridge([ap.connect_url], flavor="ardupilot", origin=origin, clock=SimulatedClock()) as br:
            assert br.wait_ready(3.0)
            s = stream_estimates(br, estimates(t_end_s=3.0))
            r = _wait_counts(ap, 2 * s.n_sent)
    # sigma 5 cm: c0 = c6 = 0.0025, c11 = 0.01 -> cbrt(2 * 0.0025^2 + 0.01^2) = 0.0476 < VISO_POS_M_NSE 0.2
    assert r.position_noise_m == pytest.approx(0.2)
    assert r.rate_window_ok and r.to_dict()["rate_window_ok"]


@pytest.mark.parametrize("flavor,messages", [("ardupilot", ["odometry", "vision_speed"]),
                                             ("px4", ["vision_position", "vision_speed"])])
def test_other_message_sets_are_accepted_too(flavor, messages, origin, estimates):
    with MockAutopilot("udpin:127.0.0.1:0", flavor=flavor) as ap:
        with Bridge([ap.connect_url], flavor=flavor, origin=origin, clock=SimulatedClock(), messages=messages) as br:
            assert br.wait_ready(3.0)
            s = stream_estimates(br, estimates(t_end_s=5.0))
            r = _wait_counts(ap, 2 * s.n_sent)
    assert r.n_rejected == 0 and r.n_accepted == 2 * s.n_sent == 300
