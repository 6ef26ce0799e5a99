"""`aim-mav track`: the track CSV contract, >= 20 Hz with no gaps, a plot, errors for bad input."""

from __future__ import annotations

import numpy as np
import pytest

from aim_mav.cli import main
from aim_mav.formats import read_track
from aim_mav.sim import load_scenario, render


@pytest.fixture(scope="module")
def demo_recording(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    return render(load_scenario("default"), out, seed=3)


def test_track_writes_contract_csv_and_plot(demo_recording, tmp_path, capsys) -> None:
    csv_path, png = tmp_path / "track.csv", tmp_path / "track.png"
    assert main(["track", str(demo_recording), "-o", str(csv_path), "--plot", str(png), "-q"]) == 0
    out = capsys.readouterr().out
    assert "error against truth.csv" in out
    tr = read_track(csv_path)
    dt = np.diff(tr.t_s)
    assert len(tr.t_s) / (tr.t_s[-1] - tr.t_s[0]) >= 19.5       # >= 20 Hz (emission stamps jitter)
    assert dt.max() < 0.1                                        # no gaps
    assert np.all(tr.sigma_m > 0) and set(tr.motion) <= {"hover", "yaw", "horizontal", "vertical"}
    assert png.stat().st_size > 1000


def test_track_paper_mode_runs(demo_recording, tmp_path) -> None:
    assert main(["track", str(demo_recording), "-o", str(tmp_path / "t.csv"), "--mode", "paper", "-q"]) == 0
    assert len(read_track(tmp_path / "t.csv").t_s) > 100


def test_track_missing_manifest_is_one_line(tmp_path, capsys) -> None:
    assert main(["track", str(tmp_path / "nope.yaml"), "-o", str(tmp_path / "t.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no such file" in err[0]


def test_track_wav_that_disagrees_with_manifest_is_one_line(tmp_path, capsys, rng) -> None:
    from aim_mav.audio import write_wav

    write_wav(tmp_path / "a1.wav", 44100, rng.normal(size=(6, 4410)))
    (tmp_path / "manifest.yaml").write_text(
        "sample_rate_hz: 48000\ndrone: dji_mini2\narrays:\n  - id: a1\n    geometry: respeaker_6mic\n"
        "    position_m: [0, 0, 0]\n    wav: a1.wav\n    channels: [0, 1, 2, 3, 4, 5]\n")
    assert main(["track", str(tmp_path / "manifest.yaml"), "-o", str(tmp_path / "t.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "AudioFormatError: a1.wav: sample rate 44100 Hz; the manifest says 48000 Hz" in err[0]
    write_wav(tmp_path / "a1.wav", 48000, rng.normal(size=(4, 4800)))
    assert main(["track", str(tmp_path / "manifest.yaml"), "-o", str(tmp_path / "t.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "a1.wav has 4 channels; respeaker_6mic" in err[0]


def test_track_never_imports_scipy_stats(demo_recording, tmp_path) -> None:
    """scipy.stats costs `aim-mav track` 0.5 s of its start (a 67 s flight tracks in ~4 s),
    so neither filterpy nor the metrics may pull it in on the way."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from aim_mav.cli import main\n"
        f"assert main(['track', {str(demo_recording)!r}, '-o', {str(tmp_path / 'track.csv')!r}, '-q']) == 0\n"
        "assert 'scipy.stats' not in sys.modules, 'scipy.stats was imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
