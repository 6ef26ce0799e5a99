"""Bridge rules one by one: clock, rate control, stale/lost/re-acquired, events, origin, ADSB, outputs."""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pytest

from aim_mav.errors import ConfigError, LinkError
from aim_mav.mavlink._dialect import mavlink
from aim_mav.mavlink.bridge import Bridge, OutputSpec
from aim_mav.mavlink.clock import MonotonicClock, SimulatedClock
from aim_mav.mavlink.mock import MockAutopilot
from aim_mav.mavlink.stream import stream_estimates

from .mavwire import Listener, RawSender


def _wait(pred, timeout_s=3.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.01)
    return False


def test_clocks_are_monotonic_unique_nonzero():
    for c in (MonotonicClock(), SimulatedClock()):
        ts = [c.now_us() for _ in range(1000)]
        assert ts[0] > 0 and all(b > a for a, b in zip(ts, ts[1:]))
    c = SimulatedClock(start_s=2.0)
    c.set_s(1.0)  # backwards: ignored
    assert c.now_us() == 2_000_000 and c.now_us() == 2_000_001
    with pytest.raises(ValueError, match="must be > 0"):
        SimulatedClock(start_s=0.0)


def test_timesync_answered_with_the_same_clock_as_positions(estimates):
    m = mavlink()
    clock = SimulatedClock(start_s=1.0)
    with Bridge([OutputSpec("udpin:127.0.0.1:0")], flavor="px4", clock=clock, timesync_interval_s=0.2) as br:
        ap = RawSender(f"udpout:127.0.0.1:{br.local_ports()[0]}", system_id=1, component_id=1)
        try:
            ap.send(m.MAVLink_heartbeat_message(m.MAV_TYPE_QUADROTOR, m.MAV_AUTOPILOT_PX4, 0, 0, 3, 3))
            assert br.wait_ready(3.0)
            usecs = []
            for e in estimates(t_end_s=3.0):
                clock.set_s(1.0 + e.t_s)
                usecs.append(br.publish(e).time_usec)
            ap.send(m.MAVLink_timesync_message(0, 777))
            replies = []
            end = time.monotonic() + 3.0
            while time.monotonic() < end and not any(x.ts1 == 777 for x in replies):
                replies += [x for x in ap.pump(0.05) if x.get_type() == "TIMESYNC"]
        finally:
            ap.close()
    reply = next(x for x in replies if x.ts1 == 777)
    assert usecs == sorted(usecs) and usecs[0] > 0
    assert usecs[-1] * 1000 < reply.tc1 < (usecs[-1] + 100_000) * 1000   # ns, on the position clock
    requests = [x for x in replies if x.tc1 == 0]                        # and the bridge initiates
    assert requests and all(x.ts1 > 0 for x in requests)


def test_rate_control_decimates_fast_input_and_keeps_20_ms_spacing(origin, estimates):
    with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot") as ap:
        with Bridge([ap.connect_url], flavor="ardupilot", origin=origin, clock=SimulatedClock(), max_rate_hz=40) as br:
            assert br.wait_ready(3.0)
            s = stream_estimates(br, estimates(rate_hz=100.0, t_end_s=10.0))
            _wait(lambda: ap.report().n_accepted >= 2 * s.n_sent)
            r = ap.report()
    assert s.dropped == {"rate": s.n_estimates - s.n_sent}
    assert 33.0 * 10 * 0.95 < s.n_sent < 34.0 * 10 * 1.05   # every third of 100 Hz: 33 Hz
    usec = np.array([p.time_usec for p in r.positions])
    assert np.diff(usec).min() >= 25_000  # (100 Hz in, every third out: 30 ms; the floor is 22 ms)
    assert r.n_rejected == 0 and 20.0 <= r.rates_hz["VISION_POSITION_ESTIMATE"] <= 50.0
    with pytest.raises(ConfigError, match="max_rate_hz=60.0: expected 20..50 Hz"):
        Bridge(["udpout:127.0.0.1:9"], max_rate_hz=60.0)


def test_stale_lost_reacquired_nlos(origin, estimates):
    est = list(estimates(t_end_s=4.0))
    with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot") as ap:
        with Bridge([ap.connect_url], flavor="ardupilot", origin=origin, clock=SimulatedClock()) as br:
            assert br.wait_ready(3.0)
            results = []
            for i, e in enumerate(est):
                if 30 <= i < 60:
                    e = dataclasses.replace(e, status="lost")
                if 70 <= i < 80:
                    e = dataclasses.replace(e, los=False)
                br.clock.set_s(1.0 + e.t_s)
                results.append(br.publish(e))
                if i == 10:
                    results.append(br.publish(e))          # the same estimate again: stale
                    results.append(br.publish(est[5]))     # an older one: stale
            time.sleep(0.2)
            st = br.status()
            r = ap.report()
    reasons = [x.reason for x in results]
    assert reasons[11] == reasons[12] == "stale" and reasons.count("stale") == 2
    assert reasons.count("lost") == 30                  # nothing sent while lost
    sent = [x for x in results if x.sent]
    assert len(sent) == len(est) - 30
    assert {x.reset_counter for x in sent[:30]} == {0} and {x.reset_counter for x in sent[30:]} == {1}
    assert tuple(e for e in st.events if e.startswith("aim-mav:")) == ("aim-mav: track 1 acquired", "aim-mav: track 1 lost", "aim-mav: track 1 re-acquired",
                             "aim-mav: track 1 NLoS", "aim-mav: track 1 LoS")
    assert r.statustexts[:3] == ("aim-mav: track 1 acquired", "aim-mav: track 1 lost", "aim-mav: track 1 re-acquired")
    assert r.n_rejected == 0 and r.resets_seen == 2     # VPE and VSE each saw the counter change


def test_lost_by_silence(origin, estimates):
    est = list(estimates(t_end_s=1.0))
    with MockAutopilot("udpin:127.0.0.1:0", flavor="px4") as ap:
        with Bridge([ap.connect_url], flavor="px4", origin=origin, clock=SimulatedClock(), lost_timeout_s=0.5) as br:
            assert br.wait_ready(3.0)
            for e in est[:10]:
                br.clock.set_s(1.0 + e.t_s)
                br.publish(e)
            br.clock.set_s(3.0)  # 1.7 s of silence
            r = br.publish(est[20])
            assert r.sent and r.reset_counter == 1
            ev = tuple(e for e in br.status().events if e.startswith("aim-mav:"))
    assert ev == ("aim-mav: track 1 acquired", "aim-mav: track 1 lost", "aim-mav: track 1 re-acquired")


def test_origin_repeated_until_acknowledged_with_the_right_target(origin):
    with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot", system_id=7, ignore_first_origins=3) as ap:
        with Bridge([ap.connect_url], flavor="ardupilot", origin=origin, origin_retry_s=0.1) as br:
            assert br.wait_ready(3.0)
            st = br.status().outputs[0]
            r = ap.report()
    assert st.peer_system == 7 and st.origin_reported
    assert r.origin_messages == 4 and r.home_set
    assert st.autopilot_origin == pytest.approx((origin.lat_deg, origin.lon_deg, origin.alt_m), abs=1e-6)


def test_ardupilot_keeps_its_first_origin_and_the_bridge_says_so(origin):
    from aim_mav.config import GeodeticOrigin

    with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot") as ap:
        s = RawSender(ap.connect_url, component_id=190)
        s.hello(origin=(origin.lat_deg + 0.001, origin.lon_deg, origin.alt_m))   # someone else set it first (111 m off)
        s.close()
        with Bridge([ap.connect_url], flavor="ardupilot", origin=origin) as br:
            assert br.wait_ready(3.0)
            time.sleep(0.05)
            ev = br.status().events
    assert any("EKF origin 111 m off site origin" in e for e in ev)
    assert ap.report().origin[0] == pytest.approx(origin.lat_deg + 0.001)
    _ = GeodeticOrigin


def test_outputs_roles_adsb_and_heartbeat(origin, estimates):
    gcs = Listener()
    try:
        with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot") as ap:
            with Bridge([OutputSpec(ap.connect_url, role="autopilot"), OutputSpec(gcs.url, role="gcs")],
                        flavor="ardupilot", origin=origin, clock=SimulatedClock()) as br:
                assert br.wait_ready(3.0)
                est = list(estimates(t_end_s=4.0))
                for e in est:
                    br.clock.set_s(1.0 + e.t_s)
                    br.publish(e)
                    br.publish(dataclasses.replace(e, track_id=2, position_m=(e.position_m[0] + 3, *e.position_m[1:])))
                    time.sleep(0.001)
                got = gcs.pump(0.5)
                hb_ap = ap.report().heartbeats_received
    finally:
        gcs.close()
    m = mavlink()
    types = {x.get_type() for x in got}
    assert "ADSB_VEHICLE" in types and "VISION_POSITION_ESTIMATE" not in types and "HEARTBEAT" in types
    adsb = [x for x in got if x.get_type() == "ADSB_VEHICLE"]
    icaos = {x.ICAO_address for x in adsb}
    assert len(icaos) == 2                                         # one stable address per track
    for icao in icaos:
        n = sum(x.ICAO_address == icao for x in adsb)
        assert n >= 4 * 1.0                                        # >= 1 Hz over 4 s of track
        assert all(x.flags & m.ADSB_FLAGS_VALID_COORDS for x in adsb if x.ICAO_address == icao)
    assert ap.report().accepted == {"VISION_POSITION_ESTIMATE": 120, "VISION_SPEED_ESTIMATE": 120}  # track 1 only
    hb = [x for x in got if x.get_type() == "HEARTBEAT"]
    assert hb[0].type == m.MAV_TYPE_ONBOARD_CONTROLLER and hb[0].get_srcComponent() == 197
    assert hb_ap >= 1


def test_heartbeat_rate_at_least_1_hz():
    gcs = Listener()
    try:
        with Bridge([gcs.url], heartbeat_hz=2.0):
            got = gcs.pump(1.6)
    finally:
        gcs.close()
    assert sum(x.get_type() == "HEARTBEAT" for x in got) >= 3
    with pytest.raises(ConfigError, match="heartbeat_hz=0.5: expected >= 1 Hz"):
        Bridge(["udpout:127.0.0.1:9"], heartbeat_hz=0.5)


def test_bad_configuration_errors(tmp_path):
    with pytest.raises(LinkError, match="unknown scheme 'htp'"):
        Bridge(["htp:127.0.0.1:1"])
    with pytest.raises(LinkError, match="port 'x' is not a number"):
        Bridge(["udpout:127.0.0.1:x"])
    with pytest.raises(ConfigError, match="at least one output"):
        Bridge([])
    with pytest.raises(ConfigError, match="GPS_INPUT needs a geodetic origin"):
        Bridge(["udpout:127.0.0.1:9"], messages=["gps_input"])
    with pytest.raises(ConfigError, match="flavor 'inav'"):
        Bridge(["udpout:127.0.0.1:9"], flavor="inav")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="message kind 'pose'"):
        Bridge(["udpout:127.0.0.1:9"], messages=["pose"])  # type: ignore[list-item]
    with pytest.raises(LinkError, match="cannot open tlog"):
        Bridge(["udpout:127.0.0.1:9"], tlog=tmp_path / "no" / "such" / "dir.tlog")


def test_gps_input_mode_to_mock(origin, estimates):
    with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot") as ap:
        with Bridge([ap.connect_url], flavor="ardupilot", origin=origin, clock=SimulatedClock(),
                    messages=["gps_input"]) as br:
            assert br.wait_ready(3.0)
            s = stream_estimates(br, estimates(t_end_s=2.0))
            _wait(lambda: ap.report().n_accepted >= s.n_sent)
    assert ap.report().accepted == {"GPS_INPUT": 60}


def test_importing_the_package_loads_no_pymavlink():
    import subprocess
    import sys

    code = "import sys, aim_mav.mavlink; print(any(k.startswith('pymavlink') for k in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "False"


def test_unannounced_jump_bumps_reset_counter(origin, estimates):
    est = list(estimates(t_end_s=2.0))
    with MockAutopilot("udpin:127.0.0.1:0", flavor="px4") as ap:
        with Bridge([ap.connect_url], flavor="px4", origin=origin, clock=SimulatedClock()) as br:
            assert br.wait_ready(3.0)
            out = []
            for i, e in enumerate(est):
                if i >= 30:   # the tracker swapped hypotheses: +4 m east, reset_counter unchanged
                    e = dataclasses.replace(e, position_m=(e.position_m[0] + 4.0, *e.position_m[1:]))
                br.clock.set_s(1.0 + e.t_s)
                out.append(br.publish(e))
            time.sleep(0.2)
            r = ap.report()
            ev = br.status().events
    assert [x.reset_counter for x in out[28:32]] == [0, 0, 1, 1]
    assert any("reset_counter bumped" in x for x in ev)
    assert r.n_rejected == 0 and r.n_accepted == 60


def test_mavlink_stage_imports_no_other_stage():
    """DESIGN.md data flow: mavlink/ never imports audio/, frontend/ or sim/ (it sees estimates only)."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parents[2] / "aim_mav" / "mavlink"
    bad = []
    for f in root.glob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else (
                [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            for n in names:
                if n.split(".")[:2] in (["aim_mav", "audio"], ["aim_mav", "frontend"], ["aim_mav", "sim"],
                                        ["aim_mav", "tracking"]) or n.startswith("pymavlink.mavutil") or n == "serial":
                    bad.append(f"{f.name}: {n}")
            if isinstance(node, ast.ImportFrom) and node.module == "pymavlink" and any(a.name == "mavutil" for a in node.names):
                bad.append(f"{f.name}: pymavlink.mavutil")
    assert not bad


def test_a_gcs_peer_needs_no_origin(origin, estimates):
    qgc = Listener()
    try:
        with Bridge([qgc.url], flavor="ardupilot", origin=origin, clock=SimulatedClock(), origin_retry_s=0.1) as br:
            qgc.wait_for("HEARTBEAT")            # (a udpin endpoint learns where we are from our first frame)
            qgc.heartbeat()
            assert br.wait_ready(3.0)            # a GCS never reports an origin: not waited for
            e = next(iter(estimates()))
            assert br.publish(e).sent
            got = qgc.pump(0.4)
            st = br.status().outputs[0]
    finally:
        qgc.close()
    assert st.peer_system == 255 and not st.origin_reported
    assert not [x for x in got if x.get_type() in ("SET_GPS_GLOBAL_ORIGIN", "SET_HOME_POSITION")]
    assert [x for x in got if x.get_type() == "VISION_POSITION_ESTIMATE"]


def test_lost_when_the_tracker_goes_silent_on_a_live_clock(origin, estimates):
    with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot") as ap:
        with Bridge([ap.connect_url], flavor="ardupilot", origin=origin, lost_timeout_s=0.3) as br:
            assert br.wait_ready(3.0)
            assert br.publish(next(iter(estimates()))).sent
            time.sleep(0.6)   # no publish at all
            ev = [e for e in br.status().events if e.startswith("aim-mav:")]
        time.sleep(0.05)
    assert ev == ["aim-mav: track 1 acquired", "aim-mav: track 1 lost"]
    assert "aim-mav: track 1 lost" in ap.report().statustexts
