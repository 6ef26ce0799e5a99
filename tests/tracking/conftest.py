"""Synthetic flights shared by the tracker tests (built once per session; seeded)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.tracking.synth import SynthRun, placement, square_flight, synthesize

SEED = 20261214


def corners_4() -> list:
    return [
        placement("a1", (-1.0, -1.0, 0.0)),
        placement("a2", (13.0, -1.0, 0.0), yaw_deg=90.0),
        placement("a3", (13.0, 13.0, 0.0)),
        placement("a4", (-1.0, 13.0, 0.0), yaw_deg=45.0),
    ]


@pytest.fixture(scope="session")
def square_one_array() -> SynthRun:
    """10 m square, one 6-mic array outside a corner, LoS throughout."""
    return synthesize(square_flight(10.0), [placement("a1", (6.0, -2.0, 0.0))], np.random.default_rng(SEED))


@pytest.fixture(scope="session")
def square_four_arrays() -> SynthRun:
    """10 m square, four arrays at the corners, each blocked (NLoS) for a while."""
    nlos = {"a1": [(10.0, 14.0)], "a2": [(20.0, 25.0)], "a3": [(30.0, 33.0)]}
    return synthesize(square_flight(10.0), corners_4(), np.random.default_rng(SEED + 1), nlos=nlos)


@pytest.fixture(scope="session")
def square_nlos_gap() -> SynthRun:
    """10 m square, one array, a 3 s NLoS interval in the middle of the second leg."""
    return synthesize(square_flight(10.0), [placement("a1", (6.0, -2.0, 0.0))], np.random.default_rng(SEED + 2),
                      nlos={"a1": [(19.0, 22.0)]})
