"""The demo's one-call API, and crash safety of the tlog."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

from aim_mav.mavlink import stream_to_mock
from aim_mav.mavlink.tlog import read_tlog

from .mavwire import Listener


def test_stream_to_mock_with_gcs_and_tlog(origin, estimates, tmp_path):
    qgc = Listener()
    try:
        res = stream_to_mock(estimates(t_end_s=10.0), flavor="px4", origin=origin, tlog=tmp_path / "d.tlog",
                             gcs=[qgc.url])
        adsb = [x for x in qgc.pump(0.3) if x.get_type() == "ADSB_VEHICLE"]
    finally:
        qgc.close()
    assert res.summary.n_sent == 300 and res.report.accepted == {"ODOMETRY": 300} and res.report.n_rejected == 0
    assert res.status.sent["ODOMETRY"] == 300
    assert len(adsb) >= 10                      # >= 1 Hz over 10 s of track
    assert sum(r.msg_type == "ODOMETRY" for r in read_tlog(res.tlog)) == 300


def test_stream_to_mock_without_origin(estimates):
    res = stream_to_mock(estimates(t_end_s=2.0), flavor="ardupilot", origin=None)
    assert res.report.n_accepted == 120 and res.report.origin is None


def test_tlog_survives_a_crash(tmp_path):
    """SIGKILL right after writing: every record written is on disk (the crash loses nothing)."""
    path = tmp_path / "crash.tlog"
    code = (
        "import sys, time\n"
        "from aim_mav.mavlink.tlog import TlogWriter\n"
        "from aim_mav.mavlink._dialect import mavlink, new_mav\n"
        "w = TlogWriter(sys.argv[1]); mav = new_mav(1, 197); m = mavlink()\n"
        "for i in range(500):\n"
        "    w.write(bytes(m.MAVLink_heartbeat_message(18, 8, 0, i, 4, 3).pack(mav)))\n"
        "print('written', flush=True)\n"
        "time.sleep(60)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code, str(path)], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "written"
        os.kill(p.pid, signal.SIGKILL)
    finally:
        p.wait(10)
    recs = list(read_tlog(path))
    assert len(recs) == 500 and all(r.msg_type == "HEARTBEAT" for r in recs)
