"""`aim-mav demo` runs end to end on the embedded default scenario: simulate, track, stream."""

from __future__ import annotations

import re

from aim_mav.audio import open_recording
from aim_mav.cli import main
from aim_mav.formats import read_track
from aim_mav.mavlink import read_tlog


def test_demo_end_to_end(tmp_path, capsys) -> None:
    assert main(["demo", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "flown:" in out and "dB SPL" in out and "error against truth" in out
    rec = open_recording(tmp_path / "manifest.yaml")
    assert rec.duration_s > 10.0 and rec.manifest.truth_csv is not None
    track = read_track(tmp_path / "track.csv")
    assert len(track.t_s) >= 19 * rec.duration_s
    m = re.search(r"(\d+) estimates sent to a mock ardupilot; (\d+) messages accepted, (\d+) rejected", out)
    assert m is not None, out
    sent, accepted, rejected = map(int, m.groups())
    assert sent >= 0.95 * len(track.t_s) and accepted >= sent and rejected == 0
    assert len(list(read_tlog(tmp_path / "demo.tlog"))) > accepted
