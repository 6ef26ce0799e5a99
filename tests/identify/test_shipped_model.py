"""The model shipped in the package: small, complete, and right on fresh simulator renders."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from aim_mav.config import load_drone, params_dir
from aim_mav.identify import UNKNOWN, Identifier, shipped_model_path

ABSENT = Path(__file__).parent / "absent_drones"


@pytest.fixture(scope="module")
def shipped() -> Identifier:
    if not shipped_model_path().is_file():
        pytest.skip("no model shipped yet")
    return Identifier.load()


def test_small_and_names_every_profile(shipped) -> None:
    assert shipped_model_path().stat().st_size <= 2 * 1024 * 1024
    profiles = sorted(f.stem for f in (params_dir() / "drones").glob("*.yaml"))
    assert sorted(c for c in shipped.classes if c != "_background") == profiles
    meta = json.loads(shipped_model_path().with_suffix(".json").read_text())
    assert meta["training"]["seed"] == 1
    assert sorted(meta["training"]["sources"]["sim"]["profiles"]) == profiles


def test_load_none_is_the_shipped_model(shipped) -> None:
    assert shipped.path == shipped_model_path()


@pytest.fixture(scope="module")
def fresh_renders():
    pytest.importorskip("aim_mav.sim")
    from aim_mav.identify import FeatureSpec
    from aim_mav.identify.simdata import sim_clips

    profiles = [load_drone(f.stem) for f in sorted((params_dir() / "drones").glob("*.yaml"))]
    # seeds 70000+ are used by neither the training tool (1000-1999 for --seed 1) nor the bench
    return sim_clips(profiles, range(70000, 70002), duration_s=3.0, spec=FeatureSpec(), tag="fresh")


def test_fresh_renders_of_every_profile(shipped, fresh_renders) -> None:
    answers = [(c.label, shipped.identify(c.audio, c.sample_rate_hz).name) for c in fresh_renders]
    correct = sum(a == b for a, b in answers)
    assert correct >= len(answers) - 1, [x for x in answers if x[0] != x[1]]


@pytest.mark.parametrize("name", ["dji_avata", "tiny_whoop"])
def test_drone_absent_from_the_set_is_unknown(shipped, name) -> None:
    pytest.importorskip("aim_mav.sim")
    from aim_mav.identify import FeatureSpec
    from aim_mav.identify.simdata import sim_clips

    clips = sim_clips([load_drone(str(ABSENT / f"{name}.yaml"))], range(70000, 70005), duration_s=3.0,
                      spec=FeatureSpec(), tag="fresh")
    answers = [shipped.identify(c.audio, c.sample_rate_hz) for c in clips]
    assert sum(a.name == UNKNOWN for a in answers) >= 4, [(a.name, round(a.distance, 1)) for a in answers]


def test_silence_and_noise_are_unknown(shipped, rng) -> None:
    fs = shipped.spec.sample_rate_hz
    for x in (np.zeros(2 * fs), 1e-3 * rng.standard_normal(2 * fs)):
        assert shipped.identify(x, fs).name == UNKNOWN
