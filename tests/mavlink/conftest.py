"""Fixtures for the MAVLink bridge tests: estimates built from a truth trajectory + seeded noise.

The tracker does not exist yet; tests drive the bridge with what it will produce: estimates
at 30 Hz in the site frame (ENU) with a 6x6 covariance, built from a truth.csv (written and
read back through aim_mav.formats, the real contract) plus noise from the seeded ``rng``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from aim_mav.config import GeodeticOrigin
from aim_mav.formats import Truth, read_truth, write_truth
from aim_mav.records import Estimate

ORIGIN = GeodeticOrigin(lat_deg=47.397742, lon_deg=8.545594, alt_m=488.0)  # an indoor lab, Zurich


@pytest.fixture
def origin() -> GeodeticOrigin:
    return ORIGIN


def make_truth(path: Path, duration_s: float = 60.0, rate_hz: float = 100.0) -> Truth:
    """A figure-eight at 1.5 m, 0.4 m/s scale, written to truth.csv and read back."""
    t = np.arange(0.0, duration_s, 1.0 / rate_hz)
    w = 2 * np.pi / 20.0
    pos = np.stack([3.0 + 2.0 * np.sin(w * t), 3.0 + 1.0 * np.sin(2 * w * t), 1.5 + 0.3 * np.sin(0.5 * w * t)], axis=-1)
    write_truth(path, t, pos, np.zeros_like(t), ["horizontal"] * len(t))
    return read_truth(path)


def estimates_from_truth(
    truth: Truth, rng: np.random.Generator, *, rate_hz: float = 30.0, sigma_m: float = 0.05,
    t_start_s: float = 0.0, t_end_s: float | None = None,
) -> Iterator[Estimate]:
    t_end = truth.t_s[-1] if t_end_s is None else t_end_s
    ts = np.arange(t_start_s, t_end, 1.0 / rate_hz)
    p = truth.position_at(ts)
    v = np.gradient(p, ts, axis=0)
    noise = rng.normal(0.0, sigma_m, size=p.shape)
    cov = np.diag([sigma_m**2, sigma_m**2, (2 * sigma_m) ** 2, 0.01, 0.01, 0.02])
    cov[0, 1] = cov[1, 0] = 0.3 * sigma_m**2   # a correlated horizontal error, as a filter gives
    for i, t in enumerate(ts):
        yield Estimate(
            t_s=float(t), position_m=tuple(float(x) for x in p[i] + noise[i]),
            velocity_m_s=tuple(float(x) for x in v[i]), covariance=cov, motion="horizontal", los=True,
            quality=0.9,
        )


@pytest.fixture
def truth(tmp_path: Path) -> Truth:
    return make_truth(tmp_path / "truth.csv")


@pytest.fixture
def estimates(truth: Truth, rng: np.random.Generator) -> Callable[..., Iterator[Estimate]]:
    def make(**kw):
        return estimates_from_truth(truth, rng, **kw)

    return make
