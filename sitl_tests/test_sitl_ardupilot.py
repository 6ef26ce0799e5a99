"""ArduCopter SITL fuses what aim-mav sends (DESIGN.md's verified configuration)."""

from __future__ import annotations

import os
import time
from collections import deque
from pathlib import Path

from aim_mav.mavlink._dialect import mavlink
from aim_mav.mavlink.bridge import Bridge
from aim_mav.mavlink.fetch import fetch_params
from aim_mav.mavlink.params import audit, read_param_file

from .harness import HOME, REPO, Seen, position_error_m, request_interval, start, stop, stream_truth

EKF_POS_HORIZ_REL, EKF_POS_HORIZ_ABS, EKF_CONST_POS_MODE = 0x08, 0x10, 0x80


def _defaults(binary: Path, tmp: Path) -> str:
    files = []
    parents = binary.resolve().parents
    guess = parents[3] / "Tools" / "autotest" / "default_params" / "copter.parm" if len(parents) > 3 else None
    copter = os.environ.get("AIM_ARDUPILOT_DEFAULTS") or (str(guess) if guess else "")
    if copter and Path(copter).is_file():
        files.append(copter)
    files.append(str(REPO / "params" / "autopilot" / "aim_mav_ardupilot.parm"))
    return ",".join(files)


def test_ardupilot_ekf3_uses_external_nav(ardupilot_sitl, tmp_path, rng):
    home = f"{HOME.lat_deg},{HOME.lon_deg},{HOME.alt_m},0"
    proc = start([str(ardupilot_sitl), "--model", "+", "--speedup", "1", "-I0", "--wipe", "--home", home,
                  "--defaults", _defaults(ardupilot_sitl, tmp_path)], cwd=tmp_path)
    seen = Seen()
    sent: deque = deque(maxlen=2000)
    try:
        time.sleep(2.0)
        with Bridge(["tcp:127.0.0.1:5760"], flavor="ardupilot", origin=HOME, tlog=tmp_path / "sitl.tlog",
                    on_message=seen.on_message) as br:
            assert br.wait_ready(30.0), f"no heartbeat/origin from SITL; see {tmp_path / 'sitl.log'}"
            # the parameters we loaded, read back live (SITL's SERIAL1 is MAVLink on TCP 5762)
            live, _ = fetch_params("tcp:127.0.0.1:5762", timeout_s=60.0)
            for msg_id in (193, 32, 164):  # EKF_STATUS_REPORT, LOCAL_POSITION_NED, SIMSTATE
                request_interval(br, msg_id, 10.0)
            stream_truth(br, seen, rng, duration_s=20.0, sent=sent)
            if os.environ.get("AIM_SITL_FLY"):
                _fly(br, seen, rng, sent)
            with seen.lock:
                flags = list(seen.ekf_flags)
                texts = list(seen.texts)
            err = position_error_m(seen, sent)
    finally:
        stop(proc)
    assert any("using external nav" in t for t in texts), texts[-20:]
    assert flags and flags[-1] & EKF_POS_HORIZ_REL and flags[-1] & EKF_POS_HORIZ_ABS, [hex(f) for f in flags[-5:]]
    assert not flags[-1] & EKF_CONST_POS_MODE
    assert err < 0.5, f"LOCAL_POSITION_NED {err:.2f} m from what we sent"
    assert not [f for f in audit(live, "ardupilot") if f.severity == "blocker"]
    assert read_param_file(REPO / "params/autopilot/aim_mav_ardupilot.parm").items() <= {
        k: float(v) for k, v in live.items()}.items()


def _fly(br: Bridge, seen: Seen, rng, sent) -> None:
    """GUIDED, arm (retried: arming is refused for ~20 s after boot), take off to 2 m, hover 10 s."""
    m = mavlink()
    br.send_message(m.MAVLink_command_long_message(1, 1, m.MAV_CMD_DO_SET_MODE, 0,
                                                   m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, 0, 0, 0, 0, 0))
    for _ in range(40):
        br.send_message(m.MAVLink_command_long_message(1, 1, m.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0))
        stream_truth(br, seen, rng, duration_s=1.0, sent=sent)
        if any("Arming motors" in t or "armed" in t.lower() for t in seen.texts[-10:]):
            break
    br.send_message(m.MAVLink_command_long_message(1, 1, m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 2.0))
    stream_truth(br, seen, rng, duration_s=15.0, sent=sent)
