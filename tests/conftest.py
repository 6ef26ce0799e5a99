"""Shared fixtures: seeded randomness and paths to the real recordings."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED_DATA = REPO.parent / "shared" / "data"


@pytest.fixture
def rng() -> np.random.Generator:
    """The only source of randomness in tests: seeded, so every run is the same."""
    return np.random.default_rng(20261214)


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """../shared/data (real propeller and motor recordings, MIT licensed)."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real recordings not found at {SHARED_DATA}")
    return SHARED_DATA
