"""`aim-mav simulate`: a short render end to end, and bad input -> one line, exit 2."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest

from aim_mav.audio.recording import open_recording
from aim_mav.cli import main
from aim_mav.errors import ConfigError
from aim_mav.formats import read_truth
from aim_mav.sim import load_scenario

GOOD = """\
name: tiny
site:
  name: tiny_room
  room: {min_m: [0, 0, 0], max_m: [6, 5, 3], reflection: {walls: 0.5, floor: 0.6}}
  arrays:
    - {id: a1, geometry: respeaker_6mic, position_m: [1, 1, 0.8]}
drone: dji_mini2
start_m: [3.0, 2.5, 1.2]
plan:
  - hover: {duration_s: 0.6}
  - horizontal: {dx_m: 0.6, speed_m_s: 1.0}
noise: {ambient_db: 30, mic_self_noise_db: 30}
"""


def write(tmp_path: Path, text: str, name: str = "scn.yaml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text), encoding="utf-8")
    return p


def test_simulate_writes_a_recording_that_opens(tmp_path, capsys):
    scn = write(tmp_path, GOOD)
    out = tmp_path / "out"
    assert main(["simulate", str(scn), "-o", str(out), "--seed", "3"]) == 0
    rec = open_recording(out / "manifest.yaml")
    m = rec.manifest
    assert m.units == "pascal" and m.sample_rate_hz == 48000 and m.drone.name == "dji_mini2"
    assert m.arrays[0].placement.geometry.name == "respeaker_6mic"
    assert m.arrays[0].placement.channels == (0, 1, 2, 3, 4, 5)
    x = rec.read_array("a1")
    assert x.shape[0] == 6 and abs(rec.duration_s - load_scenario_duration(scn)) < 1e-3
    level_db = 20 * np.log10(np.sqrt(np.mean(x**2)) / 20e-6)
    assert 55.0 < level_db < 75.0  # 77 dB at 1 m, ~2.4 m away, plus reflections
    truth = read_truth(out / "truth.csv")
    assert set(truth.motion) == {"hover", "horizontal"}
    assert truth.position_m[-1] == pytest.approx([3.6, 2.5, 1.2], abs=1e-3)
    assert "wrote" in capsys.readouterr().out
    # deterministic for a seed
    out2 = tmp_path / "out2"
    assert main(["simulate", str(scn), "-o", str(out2), "--seed", "3", "-q"]) == 0
    assert (out / "a1.wav").read_bytes() == (out2 / "a1.wav").read_bytes()


def load_scenario_duration(path: Path) -> float:
    from aim_mav.sim import plan_duration_s

    s = load_scenario(path)
    return plan_duration_s(list(s.plan), s.flight)


BAD = [
    (GOOD.replace("drone: dji_mini2\n", ""), "missing key 'drone'"),
    (GOOD.replace("start_m: [3.0, 2.5, 1.2]", "start_m: middle"), r"start_m: expected a list of 3 numbers, got 'middle'"),
    (GOOD.replace("duration_s: 0.6", "duration_s: soon"), r"plan\[0\]\.hover\.duration_s: expected a number"),
    (GOOD.replace("geometry: respeaker_6mic", "geometry: respeaker_9mic"), r"unknown array 'respeaker_9mic'"),
    (GOOD.replace("drone: dji_mini2", "drone: dji_mavic9"), r"drone: unknown drone 'dji_mavic9'"),
    (GOOD.replace("- hover: {duration_s: 0.6}", "- loop: {duration_s: 0.6}"), r"plan\[0\]: expected one of hover\|"),
    (GOOD.replace("noise: {ambient_db: 30,", "noise: {ambient_db: [30],"), r"noise\.ambient_db: expected a number"),
    ("name: x\nsite: no_such_hall\ndrone: dji_mini2\nstart_m: [1, 1, 1]\nplan: [{hover: {duration_s: 1}}]\n",
     r"site: unknown site 'no_such_hall'"),
    (GOOD.split("plan:")[0] + "plan: 5\n", r"plan: expected a list of mappings, got 5"),
    (GOOD.replace("speed_m_s: 1.0}", "speed_m_s: -1.0}"), r"plan\[1\]\.horizontal\.speed_m_s: expected a number > 0"),
]


@pytest.mark.parametrize("text,message", BAD)
def test_bad_scenario_is_one_line_exit_2(tmp_path, capsys, text, message):
    scn = write(tmp_path, text)
    with pytest.raises(ConfigError, match=message):
        load_scenario(scn)
    assert main(["simulate", str(scn), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("aim-mav simulate: ConfigError:"), err
    assert "Traceback" not in err[0]


def test_flight_leaving_the_room_is_one_line_exit_2(tmp_path, capsys):
    scn = write(tmp_path, GOOD.replace("dx_m: 0.6", "dx_m: 6.0"))
    assert main(["simulate", str(scn), "-o", str(tmp_path / "o"), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "the drone leaves the room" in err[0] and "t=" in err[0], err


def test_flight_through_an_obstacle_warns(tmp_path):
    text = GOOD.replace("  arrays:\n", "  obstacles:\n    - {name: crate, min_m: [3.2, 2.0, 0.0], max_m: [3.4, 3.0, 2.0]}\n  arrays:\n")
    scn = load_scenario(write(tmp_path, text))
    from aim_mav.errors import AimWarning
    from aim_mav.sim import render_audio

    with pytest.warns(AimWarning, match="flies through obstacle 'crate'"):
        render_audio(scn)


def test_profile_outside_params_is_copied_beside_the_manifest(tmp_path):
    prof = (Path(__file__).resolve().parents[2] / "params" / "drones" / "dji_mini2.yaml").read_text()
    (tmp_path / "my_quad.yaml").write_text(prof.replace("name: dji_mini2", "name: my_quad"))
    scn = write(tmp_path, GOOD.replace("drone: dji_mini2", "drone: my_quad.yaml"))
    out = tmp_path / "out"
    assert main(["simulate", str(scn), "-o", str(out), "-q"]) == 0
    rec = open_recording(out / "manifest.yaml")
    assert rec.manifest.drone.name == "my_quad" and (out / "drone.yaml").is_file()


def test_missing_scenario_file(tmp_path, capsys):
    assert main(["simulate", str(tmp_path / "nope.yaml"), "-o", str(tmp_path / "o")]) == 2
    assert "unknown scenario" in capsys.readouterr().err


def test_base_scenario_merges(tmp_path):
    write(tmp_path, GOOD, "base.yaml")
    child = write(tmp_path, "base: base.yaml\nname: child\nstart_m: [2.0, 2.0, 1.0]\n", "child.yaml")
    s = load_scenario(child)
    assert s.name == "child" and s.start_m == (2.0, 2.0, 1.0) and len(s.plan) == 2
