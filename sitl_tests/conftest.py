"""SITL fixtures. Without AIM_ARDUPILOT_SITL / AIM_PX4_SITL every test skips, saying how to run it."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

HOW = ("set {var}=/path/to/{binary} to run (no SITL binary can be downloaded or built here); "
       "see sitl_tests/README.md")


def _binary(var: str, binary: str) -> Path:
    p = os.environ.get(var)
    if not p:
        pytest.skip(HOW.format(var=var, binary=binary))
    path = Path(p).expanduser()
    if not (path.is_file() and os.access(path, os.X_OK)):
        pytest.fail(f"{var}={p}: not an executable file")
    return path


@pytest.fixture
def ardupilot_sitl() -> Path:
    return _binary("AIM_ARDUPILOT_SITL", "arducopter (ardupilot/build/sitl/bin/arducopter)")


@pytest.fixture
def px4_sitl() -> Path:
    return _binary("AIM_PX4_SITL", "px4 (PX4-Autopilot/build/px4_sitl_default/bin/px4)")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261214)
