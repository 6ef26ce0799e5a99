"""A second, independent MAVLink implementation decodes our stream: MAVSDK (C++ core, libmav).

The installed ``mavsdk`` (4.x) wraps the C++ library in-process (cmavsdk via ctypes; no
mavsdk_server process). Its MavlinkDirect plugin subscribes to any message by name and hands
over the decoded fields as JSON, which we compare with what we encoded. NaN comes back as
JSON null.
"""

from __future__ import annotations

import json
import math
import socket
import time

import numpy as np
import pytest

from aim_mav.mavlink.bridge import Bridge
from aim_mav.mavlink.clock import SimulatedClock
from aim_mav.mavlink.frames import cov_enu_to_ned, enu_to_ned

mavsdk = pytest.importorskip("mavsdk")
if int(mavsdk.__version__.split(".")[0]) < 4:  # 2.x/3.x drive a mavsdk_server process over gRPC instead
    pytest.skip(f"needs mavsdk >= 4 (in-process core with MavlinkDirect), found {mavsdk.__version__}",
                allow_module_level=True)


def _free_udp_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


@pytest.fixture
def sdk_link():
    from mavsdk import Configuration, Mavsdk

    port = _free_udp_port()
    sdk = Mavsdk(Configuration.create_manual(245, 190, True))  # a GCS that heartbeats
    assert int(sdk.add_any_connection(f"udpin://127.0.0.1:{port}")) == 0
    yield sdk, port
    sdk.destroy()


def _f32(x: float) -> float:
    return float(np.float32(x))


def _same(a, b) -> bool:
    if b is None or (isinstance(b, float) and math.isnan(b)):
        return a is None or (isinstance(a, float) and math.isnan(a))
    return a == pytest.approx(_f32(b), rel=1e-6, abs=1e-7)


@pytest.mark.parametrize("flavor,msg_name", [("ardupilot", "VISION_POSITION_ESTIMATE"), ("px4", "ODOMETRY")])
def test_mavsdk_decodes_what_we_encoded(sdk_link, flavor, msg_name, estimates):
    from mavsdk.plugins.mavlink_direct import MavlinkDirect

    sdk, port = sdk_link
    got: list = []
    with Bridge([f"udpout:127.0.0.1:{port}"], flavor=flavor, clock=SimulatedClock()) as br:
        end = time.monotonic() + 5.0
        while not sdk.get_systems() and time.monotonic() < end:
            time.sleep(0.02)
        system = sdk.get_systems()[0]
        assert system.get_system_id() == 1 and 197 in system.component_ids()
        direct = MavlinkDirect(system)
        direct.subscribe_message(msg_name, lambda m, _ud: got.append(m))
        assert br.wait_ready(3.0)  # MAVSDK's heartbeat makes it our peer
        sent = {}
        for e in estimates(t_end_s=1.0):
            br.clock.set_s(e.t_s + 1.0)
            r = br.publish(e)
            assert r.sent
            sent[r.time_usec] = e
            time.sleep(0.002)
        end = time.monotonic() + 3.0
        while len(got) < len(sent) and time.monotonic() < end:
            time.sleep(0.02)
    assert len(got) == len(sent) == 30
    for m in got:
        assert m.system_id == 1 and m.component_id == 197
        f = json.loads(m.fields_json)
        usec = f["usec"] if msg_name == "VISION_POSITION_ESTIMATE" else f["time_usec"]
        e = sent[usec]
        ned = enu_to_ned(e.position_m)
        assert _same(f["x"], ned[0]) and _same(f["y"], ned[1]) and _same(f["z"], ned[2])
        cov = f["covariance"] if msg_name == "VISION_POSITION_ESTIMATE" else f["pose_covariance"]
        cn = cov_enu_to_ned(e.covariance[:3, :3])
        assert _same(cov[0], cn[0, 0]) and _same(cov[1], cn[0, 1]) and _same(cov[6], cn[1, 1])
        assert _same(cov[11], cn[2, 2]) and cov[15] == cov[18] == cov[20] == 1e4
        assert f["reset_counter"] == 0
        if msg_name == "VISION_POSITION_ESTIMATE":
            assert f["roll"] is None and f["pitch"] is None and f["yaw"] is None
        else:
            assert f["frame_id"] == 1 and f["child_frame_id"] == 1 and f["estimator_type"] == 2
            assert f["quality"] == 90 and all(q is None for q in f["q"])
            vn = enu_to_ned(e.velocity_m_s)
            assert _same(f["vx"], vn[0]) and _same(f["vy"], vn[1]) and _same(f["vz"], vn[2])
