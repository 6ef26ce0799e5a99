"""PX4 SITL (SIH, no Gazebo) EKF2 fuses aim-mav's ODOMETRY (estimator VISION, LOCAL_NED)."""

from __future__ import annotations

import struct
import time
from collections import deque

from aim_mav.mavlink._dialect import mavlink
from aim_mav.mavlink.bridge import Bridge
from aim_mav.mavlink.params import read_param_file

from .harness import HOME, REPO, Seen, position_error_m, request_interval, start, stop, stream_truth

ESTIMATOR_POS_HORIZ_REL, ESTIMATOR_POS_HORIZ_ABS = 0x08, 0x10


def test_px4_ekf2_uses_external_vision(px4_sitl, tmp_path, rng):
    m = mavlink()
    params = read_param_file(REPO / "params" / "autopilot" / "aim_mav_px4.params")
    build = px4_sitl.resolve().parents[1]              # build/px4_sitl_default
    env = {
        "PX4_SYS_AUTOSTART": "10040", "PX4_SIM_MODEL": "sihsim_quadx",     # SIH quadrotor, no external simulator
        "PX4_HOME_LAT": str(HOME.lat_deg), "PX4_HOME_LON": str(HOME.lon_deg), "PX4_HOME_ALT": str(HOME.alt_m),
        # PX4 >= 1.15 applies PX4_PARAM_<NAME> at startup; we also PARAM_SET them below
        **{f"PX4_PARAM_{k}": (str(int(v)) if float(v).is_integer() else str(v)) for k, v in params.items()},
    }
    (tmp_path / "rootfs").mkdir()
    # px4 [-d daemon] [-i instance] [-s startup script, relative to the working dir] [-w working dir] <ROMFS etc dir>
    proc = start([str(px4_sitl), "-d", "-i", "0", "-s", "etc/init.d-posix/rcS", "-w", str(tmp_path / "rootfs"),
                  str(build / "etc")], cwd=tmp_path / "rootfs", env=env)
    seen = Seen()
    sent: deque = deque(maxlen=2000)
    try:
        time.sleep(3.0)
        # PX4's onboard (API) link: listens on 14580, sends to 14540
        with Bridge(["udpin:127.0.0.1:14540"], flavor="px4", origin=HOME, tlog=tmp_path / "sitl.tlog",
                    on_message=seen.on_message) as br:
            assert br.wait_ready(30.0), f"no heartbeat/origin from PX4; see {tmp_path / 'rootfs' / 'sitl.log'}"
            for k, v in params.items():
                ptype = m.MAV_PARAM_TYPE_INT32 if float(v).is_integer() else m.MAV_PARAM_TYPE_REAL32
                if ptype == m.MAV_PARAM_TYPE_INT32:   # PX4 sends int params bit-cast in the float field
                    value = struct.unpack("<f", struct.pack("<i", int(v)))[0]
                else:
                    value = float(v)
                br.send_message(m.MAVLink_param_set_message(1, 1, k.encode(), value, ptype))
            for msg_id in (230, 32, 115):  # ESTIMATOR_STATUS, LOCAL_POSITION_NED, HIL_STATE_QUATERNION
                request_interval(br, msg_id, 10.0)
            stream_truth(br, seen, rng, duration_s=25.0, sent=sent)
            with seen.lock:
                flags = list(seen.ekf_flags)
            err = position_error_m(seen, sent)
    finally:
        stop(proc)
    assert flags and flags[-1] & ESTIMATOR_POS_HORIZ_REL, [hex(f) for f in flags[-5:]]
    assert err < 0.5, f"LOCAL_POSITION_NED {err:.2f} m from what we sent"
