"""tlog round trip: everything sent and received is in it, in order, and pymavlink opens it."""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
from pathlib import Path
from collections import Counter

import pytest

from aim_mav.mavlink._dialect import mavlink, new_mav
from aim_mav.mavlink.bridge import Bridge
from aim_mav.mavlink.clock import SimulatedClock
from aim_mav.mavlink.mock import MockAutopilot
from aim_mav.mavlink.stream import stream_estimates
from aim_mav.mavlink.tlog import TlogWriter, read_tlog


def test_write_then_read_round_trip(tmp_path):
    m = mavlink()
    mav = new_mav(1, 197)
    frames = []
    for i in range(50):
        msg = m.MAVLink_vision_position_estimate_message(1000 + i, float(i), 0.0, 0.0, 0.0, 0.0, 0.0, [0.0] * 21, 0)
        frames.append(bytes(msg.pack(mav)))
        mav.seq = (mav.seq + 1) % 256
    with TlogWriter(tmp_path / "a.tlog") as w:
        for i, f in enumerate(frames):
            w.write(f, unix_us=1_700_000_000_000_000 + i)
    recs = list(read_tlog(tmp_path / "a.tlog"))
    assert [r.frame for r in recs] == frames
    assert [r.unix_us for r in recs] == [1_700_000_000_000_000 + i for i in range(50)]
    assert (tmp_path / "a.tlog").stat().st_size == sum(8 + len(f) for f in frames)  # nothing else in the file


def test_flushed_per_record(tmp_path):
    """A crash loses nothing already written: the bytes are in the file before close()."""
    w = TlogWriter(tmp_path / "b.tlog")
    msg = mavlink().MAVLink_heartbeat_message(18, 8, 0, 0, 4, 3)
    w.write(bytes(msg.pack(new_mav(1, 197))))
    assert (tmp_path / "b.tlog").stat().st_size > 8  # visible to another reader at once
    w.close()


def test_bridge_tlog_has_both_directions_in_order_and_mavlogdump_opens_it(tmp_path, origin, estimates):
    path = tmp_path / "flight.tlog"
    with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot") as ap:
        with Bridge([ap.connect_url], flavor="ardupilot", origin=origin, clock=SimulatedClock(), tlog=path) as br:
            assert br.wait_ready(3.0)
            stream_estimates(br, estimates(t_end_s=5.0))
            time.sleep(0.2)
        st = br.status()
    recs = list(read_tlog(path))
    sent = Counter(r.msg_type for r in recs if r.src_component == 197)
    got = Counter(r.msg_type for r in recs if r.src_component == 1)
    assert sent == Counter(st.sent)                       # every frame we sent, exactly once
    assert got["HEARTBEAT"] >= 1 and got["GPS_GLOBAL_ORIGIN"] >= 1 and got["TIMESYNC"] >= 1
    assert sum(got.values()) == st.outputs[0].frames_in   # every frame we received
    assert all(a.unix_us <= b.unix_us for a, b in zip(recs, recs[1:]))  # in order
    # our VISION_POSITION_ESTIMATE timestamps are increasing in the log
    usecs = [new_mav(255, 0).parse_buffer(r.frame)[0].usec for r in recs if r.msg_type == "VISION_POSITION_ESTIMATE"]
    assert usecs == sorted(usecs) and len(set(usecs)) == len(usecs) == 150

    # pymavlink's own reader (what mavlogdump.py and MAVExplorer use)
    code = (
        "import sys; from pymavlink import mavutil\n"
        "f = mavutil.mavlink_connection(sys.argv[1], dialect='ardupilotmega')\n"
        "n = 0\n"
        "while True:\n"
        "    m = f.recv_match()\n"
        "    if m is None: break\n"
        "    n += m.get_type() == 'VISION_POSITION_ESTIMATE'\n"
        "print(n)\n"
    )
    out = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True, timeout=60,
                         env={"MAVLINK20": "1", "PATH": "/usr/bin:/bin"})
    assert out.returncode == 0, out.stderr
    assert int(out.stdout.strip()) == 150


def test_mavlogdump_script_opens_the_tlog(tmp_path, origin, estimates):
    # pymavlink installs its scripts beside the interpreter (a venv's bin/), which need not be on PATH
    script = shutil.which("mavlogdump.py", path=str(Path(sys.executable).parent)) or shutil.which("mavlogdump.py")
    if script is None:
        pytest.fail("mavlogdump.py is neither beside the interpreter nor on PATH: pymavlink installs it")
    path = tmp_path / "f.tlog"
    with MockAutopilot("udpin:127.0.0.1:0", flavor="px4") as ap:
        with Bridge([ap.connect_url], flavor="px4", origin=origin, clock=SimulatedClock(), tlog=path) as br:
            assert br.wait_ready(3.0)
            stream_estimates(br, estimates(t_end_s=2.0))
            time.sleep(0.1)
    out = subprocess.run([script, "--types", "ODOMETRY", str(path)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    lines = [ln for ln in out.stdout.splitlines() if "ODOMETRY" in ln]
    assert len(lines) == 60
