"""Identification on simulator renders: a small model trained on a few profiles names
held-out renders of them and answers "unknown" for a profile it never heard."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("aim_mav.sim")

from aim_mav.config import load_drone  # noqa: E402
from aim_mav.identify import UNKNOWN, FeatureSpec  # noqa: E402

KNOWN = ("crazyflie21", "dji_mini2", "generic_octocopter")
ABSENT = "generic_5inch"   # tri-blade, 605 Hz BPF: between the Mini 2 and the Crazyflie
CLIP_S = 1.5


@pytest.fixture(scope="session")
def sim_model(trainer, tmp_path_factory):
    spec = FeatureSpec()
    profiles = [load_drone(n) for n in KNOWN]
    train = trainer.sim_clips(profiles, range(0, 12), duration_s=CLIP_S, spec=spec, tag="train")
    cal = trainer.sim_clips(profiles, range(100, 104), duration_s=CLIP_S, spec=spec, tag="cal")
    test = trainer.sim_clips(profiles, range(200, 206), duration_s=CLIP_S, spec=spec, tag="test")
    absent = trainer.sim_clips([load_drone(ABSENT)], range(200, 210), duration_s=CLIP_S, spec=spec, tag="test")
    rng = np.random.default_rng(5)
    # outlier exposure: made-up drones unlike the known three (never the absent one)
    others = trainer.other_drones(profiles, np.random.default_rng(6), 15)
    train += trainer.sim_clips(others[:12], [300], duration_s=CLIP_S, spec=spec, tag="train", label="_background")
    cal += trainer.sim_clips(others[12:], [600], duration_s=CLIP_S, spec=spec, tag="cal", label="_background")
    train, cal, test = trainer.with_background(train, cal, test, rng, n_train=10, duration_s=CLIP_S, spec=spec)
    out = tmp_path_factory.mktemp("sim_model") / "identifier.onnx"
    res = trainer.train_and_export(train, cal, test, out=out, spec=spec, seed=11, epochs=12, hidden=24, copies=1,
                                   log=lambda *_: None)
    return res, absent


def test_held_out_renders_are_identified(sim_model) -> None:
    res, _ = sim_model
    drone = [r for r in res.test_results if r.label != "_background"]
    assert len(drone) == 18
    correct = np.mean([r.name == r.label for r in drone])
    # a tiny model (12 renders per profile, seconds of training): >= 85 %, no confusion
    # between drones; the shipped model's figure comes from tools/bench_identify.py
    assert correct >= 0.85, [(r.label, r.name) for r in drone if r.name != r.label]
    assert all(r.name in (r.label, UNKNOWN) for r in drone)


def test_profile_absent_from_training_is_unknown(sim_model, trainer) -> None:
    res, absent = sim_model
    answers = trainer.identify_clips(res.identifier, absent)
    share = np.mean([a.name == UNKNOWN for a in answers])
    assert share >= 0.9, [(a.name, round(a.distance, 1)) for a in answers]
