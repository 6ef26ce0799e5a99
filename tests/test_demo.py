"""`aim-mav demo` runs end to end on the embedded default scenario."""

from __future__ import annotations

from aim_mav.audio import open_recording
from aim_mav.cli import main


def test_demo_renders_and_summarises(tmp_path, capsys) -> None:
    assert main(["demo", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "flown:" in out and "dB SPL" in out
    rec = open_recording(tmp_path / "manifest.yaml")
    assert rec.duration_s > 10.0 and rec.manifest.truth_csv is not None
