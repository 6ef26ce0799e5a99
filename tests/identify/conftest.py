"""Fixtures of the identifier tests: the training tool and a tiny model trained on the real clips."""

from __future__ import annotations

import importlib.util
import os
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
TOOL = REPO / "tools" / "train_identifier.py"


def load_tool():
    """tools/train_identifier.py as a module (it needs torch: skip when torch is absent)."""
    pytest.importorskip("torch")
    name = "aim_mav_tools_train_identifier"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, TOOL)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="session")
def trainer():
    return load_tool()


@pytest.fixture(scope="session")
def real_clip_folder(shared_data: Path, tmp_path_factory) -> Path:
    """The two real clip sets as a labelled folder (one sub-folder per class)."""
    root = tmp_path_factory.mktemp("labelled")
    for label in ("crazyflie_propellers", "motor_throttle_clips"):
        os.symlink(shared_data / label, root / label)
    return root


@pytest.fixture(scope="session")
def real_model(trainer, real_clip_folder: Path, tmp_path_factory):
    """A tiny model trained on the real clips: (TrainResult, train, cal, test clips)."""
    from aim_mav.identify.dataset import load_clip_folder
    from aim_mav.identify.features import FeatureSpec

    spec = FeatureSpec()
    clips = load_clip_folder(real_clip_folder, spec)
    rng = np.random.default_rng(20261214)
    train, cal, test = trainer._split_clips(clips, rng, test_fraction=0.25, cal_fraction=0.2)
    out = tmp_path_factory.mktemp("real_model") / "identifier.onnx"
    res = trainer.train_and_export(train, cal, test, out=out, spec=spec, seed=7, epochs=12, hidden=16, copies=2,
                                   log=lambda *_: None)
    return res, train, cal, test


@pytest.fixture
def model_copy(tmp_path: Path, request) -> Path:
    """A writable copy (.onnx + .json) of a working model: the shipped one, or else the
    real-clip model (which needs torch)."""
    from aim_mav.identify import Identifier, shipped_model_path

    src = shipped_model_path()
    try:
        Identifier.load(src)
    except Exception:
        res = request.getfixturevalue("real_model")[0]
        src = res.identifier.path
    dst = tmp_path / "model.onnx"
    shutil.copy(src, dst)
    shutil.copy(src.with_suffix(".json"), dst.with_suffix(".json"))
    return dst
