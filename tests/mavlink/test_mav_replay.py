"""``aim-mav replay``: a tracked recording or a track CSV, to a mock autopilot."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from aim_mav.cli import main
from aim_mav.errors import AudioFormatError
from aim_mav.formats import write_track
from aim_mav.mavlink.mock import MockAutopilot
from aim_mav.mavlink.tlog import read_tlog
from aim_mav.runtime.cmd_replay import estimates_for_recording, estimates_from_track

from .conftest import estimates_from_truth, make_truth


@pytest.fixture
def recording(tmp_path, origin):
    make_truth(tmp_path / "truth.csv", duration_s=10.0)
    (tmp_path / "a1.wav").write_bytes(b"")  # only --track streams run on this fixture
    m = {
        "sample_rate_hz": 48000,
        "origin": {"lat_deg": origin.lat_deg, "lon_deg": origin.lon_deg, "alt_m": origin.alt_m},
        "arrays": [{"id": "a1", "geometry": "respeaker_4mic", "position_m": [0, 0, 0], "wav": "a1.wav",
                    "channels": [0, 1, 2, 3]}],
    }
    path = tmp_path / "manifest.yaml"
    path.write_text(yaml.safe_dump(m))
    return path


@pytest.fixture
def track_300(tmp_path, rng, truth):
    """A 10 s, 30 Hz track CSV of the fixture flight (truth + noise): 300 estimates."""
    path = tmp_path / "track300.csv"
    write_track(path, estimates_from_truth(truth, rng, t_end_s=10.0))
    return path


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """A real, short simulated recording (the default scenario's first 8 s)."""
    import dataclasses

    from aim_mav.sim import load_scenario, render

    scn = dataclasses.replace(load_scenario("default"), duration_s=8.0)
    return render(scn, tmp_path_factory.mktemp("rendered"), seed=5)


def test_replay_streams_what_the_tracker_estimates(rendered, tmp_path, capsys):
    from aim_mav.runtime.pipeline import track_recording

    tracked = track_recording(rendered).estimates
    streamed = list(estimates_for_recording(rendered))
    assert [e.position_m for e in streamed] == [e.position_m for e in tracked] and len(tracked) >= 150
    with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot") as ap:
        assert main(["replay", str(rendered), "--mavlink", ap.connect_url, "--wait-s", "3"]) == 0
        import time

        time.sleep(0.2)
        r = ap.report()
    assert r.n_rejected == 0 and r.accepted["VISION_POSITION_ESTIMATE"] >= 0.95 * len(tracked)
    assert f"of {len(tracked)} estimates sent" in capsys.readouterr().out


def test_replay_to_mock_all_accepted_with_tlog(recording, track_300, tmp_path, capsys):
    tlog = tmp_path / "r.tlog"
    with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot") as ap:
        rc = main(["replay", str(recording), "--mavlink", ap.connect_url, "--track", str(track_300), "--tlog", str(tlog),
                   "--wait-s", "3"])
        import time

        time.sleep(0.2)
        r = ap.report()
    assert rc == 0
    assert r.n_accepted == 600 and r.n_rejected == 0
    out = capsys.readouterr().out
    assert "replay: 300 of 300 estimates sent" in out
    assert sum(1 for x in read_tlog(tlog) if x.msg_type == "VISION_POSITION_ESTIMATE") == 300


def test_replay_track_csv_px4(recording, tmp_path, rng, truth):
    track = tmp_path / "track.csv"
    write_track(track, estimates_from_truth(truth, rng, t_end_s=5.0))
    est = list(estimates_from_track(track))
    assert len(est) == 150 and est[0].covariance[0, 0] == pytest.approx(0.05**2, rel=0.01)
    with MockAutopilot("tcpin:127.0.0.1:0", flavor="px4") as ap:
        assert main(["replay", str(recording), "--mavlink", ap.connect_url, "--flavor", "px4", "--track", str(track),
                     "--wait-s", "3"]) == 0
        import time

        time.sleep(0.2)
        r = ap.report()
    assert r.accepted == {"ODOMETRY": 150} and r.n_rejected == 0


def test_replay_errors(recording, tmp_path, capsys):
    assert main(["replay", str(recording), "--mavlink", "udpout:127.0.0.1:9", "--wait-s", "0.3"]) == 2
    assert "no autopilot heartbeat within 0 s" in capsys.readouterr().err
    assert main(["replay", str(recording), "--mavlink", "udpout:127.0.0.1:9", "--origin", "north"]) == 2
    assert "expected LAT,LON,ALT" in capsys.readouterr().err
    with pytest.raises(AudioFormatError, match=r"a1.wav: not a readable WAV file"):
        next(estimates_for_recording(recording))


def test_replay_realtime_paces_the_stream(recording, tmp_path, rng, truth):
    import time

    track = tmp_path / "short.csv"
    write_track(track, estimates_from_truth(truth, rng, t_end_s=1.0))
    with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot") as ap:
        t0 = time.monotonic()
        assert main(["replay", str(recording), "--mavlink", ap.connect_url, "--track", str(track), "--realtime",
                     "--wait-s", "3"]) == 0
        wall = time.monotonic() - t0
        time.sleep(0.2)
        r = ap.report()
    assert wall >= 0.95                      # 30 estimates at recording pace
    # on a loaded machine a late sample may land < 22 ms before the next one, which the rate
    # control then drops (by design: never closer than ArduPilot accepts)
    assert r.n_accepted >= 54 and r.n_rejected == 0
    assert 25.0 < r.rates_hz["VISION_POSITION_ESTIMATE"] < 35.0


def test_mock_autopilot_process_and_replay_end_to_end(recording, track_300, tmp_path):
    """The two verbs as users run them: a mock-autopilot process, replay pointed at it."""
    import json
    import socket
    import subprocess
    import sys

    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    report = tmp_path / "report.json"
    p = subprocess.Popen([sys.executable, "-m", "aim_mav.cli", "mock-autopilot", "--listen", f"udpin:127.0.0.1:{port}",
                          "--flavor", "px4", "--duration-s", "6", "--report", str(report)],
                         stdout=subprocess.PIPE, text=True)
    try:
        assert "listening on" in p.stdout.readline()
        assert main(["replay", str(recording), "--mavlink", f"udpout:127.0.0.1:{port}", "--flavor", "px4",
                     "--track", str(track_300), "--wait-s", "4"]) == 0
        out, _ = p.communicate(timeout=20)
    finally:
        p.kill()
    d = json.loads(report.read_text())
    assert d["accepted"] == {"ODOMETRY": 300} and d["n_rejected"] == 0 and d["rate_window_ok"]
    assert "accepted 300, rejected 0" in out


def test_replay_signed_with_gcs_and_message_choice(recording, track_300, tmp_path):
    import time

    from .mavwire import Listener

    key = tmp_path / "key"
    key.write_bytes(bytes(range(100, 132)))
    qgc = Listener()
    try:
        with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot", signing_key=key.read_bytes()) as ap:
            assert main(["replay", str(recording), "--mavlink", ap.connect_url, "--gcs", qgc.url, "--track", str(track_300),
                         "--messages", "odometry,vision_speed", "--signing-key", str(key), "--wait-s", "3"]) == 0
            time.sleep(0.2)
            r = ap.report()
        got = qgc.pump(0.3)
    finally:
        qgc.close()
    assert r.accepted == {"ODOMETRY": 300, "VISION_SPEED_ESTIMATE": 300} and r.n_rejected == 0
    assert r.unsigned_rejected == 0 and r.heartbeats_received >= 1
    adsb = [x for x in got if x.get_type() == "ADSB_VEHICLE"]
    assert adsb and not [x for x in got if x.get_type() == "ODOMETRY"]   # markers to the GCS, nav to the autopilot
    assert got and all(x.get_msgbuf()[2] & 0x01 for x in got)             # signed (incompat flag) on every link


def test_audit_gps_input_mode():
    from aim_mav.mavlink.params import audit

    f = {x.param: x for x in audit({"AHRS_EKF_TYPE": 3, "GPS1_TYPE": 1, "EK3_SRC1_POSXY": 3}, "ardupilot",
                                   mode="gps_input")}
    assert f["GPS1_TYPE"].severity == "blocker" and f["GPS1_TYPE"].set_to == "14"
    assert f["EK3_SRC1_POSXY"].severity == "ok"
