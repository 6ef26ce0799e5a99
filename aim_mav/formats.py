"""File contracts relied on by tools outside the repo (DESIGN.md): truth and track CSV.

``truth.csv``:  ``t_s,x_m,y_m,z_m,yaw_deg,motion``
``track.csv``:  ``t_s,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,sigma_x_m,sigma_y_m,sigma_z_m,motion,los,quality``

Both in the site frame (ENU, metres). Writers and readers live together so that a
write-then-read round trip is the test of the contract.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aim_mav.errors import ConfigError
from aim_mav.records import MOTIONS, Estimate

__all__ = [
    "TRUTH_COLUMNS",
    "TRACK_COLUMNS",
    "Truth",
    "Track",
    "write_truth",
    "read_truth",
    "TrackWriter",
    "write_track",
    "read_track",
]

TRUTH_COLUMNS = ("t_s", "x_m", "y_m", "z_m", "yaw_deg", "motion")
TRACK_COLUMNS = (
    "t_s", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s",
    "sigma_x_m", "sigma_y_m", "sigma_z_m", "motion", "los", "quality",
)


@dataclass(frozen=True, eq=False)
class Truth:
    """Ground truth of a simulated flight: ``position_m`` [shape=(n, 3)] at ``t_s`` [shape=(n,)]."""

    t_s: np.ndarray
    position_m: np.ndarray
    yaw_deg: np.ndarray
    motion: tuple[str, ...]

    def position_at(self, t_s: np.ndarray | float) -> np.ndarray:
        """Linear interpolation of the true position at times ``t_s``."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        return np.stack([np.interp(t, self.t_s, self.position_m[:, k]) for k in range(3)], axis=-1)

    def motion_at(self, t_s: np.ndarray | float) -> list[str]:
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        idx = np.clip(np.searchsorted(self.t_s, t, side="right") - 1, 0, len(self.t_s) - 1)
        return [self.motion[i] for i in idx]


@dataclass(frozen=True, eq=False)
class Track:
    """A track CSV in memory; arrays of shape (n,) or (n, 3)."""

    t_s: np.ndarray
    position_m: np.ndarray
    velocity_m_s: np.ndarray
    sigma_m: np.ndarray
    motion: tuple[str, ...]
    los: np.ndarray
    quality: np.ndarray


def write_truth(path: str | os.PathLike[str], t_s, position_m, yaw_deg, motion: Iterable[str]) -> None:
    pos = np.asarray(position_m, dtype=float)
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(TRUTH_COLUMNS)
        for t, p, y, m in zip(t_s, pos, yaw_deg, motion):
            if m not in MOTIONS:
                raise ValueError(f"motion={m!r} must be one of {MOTIONS}")
            w.writerow([f"{t:.6f}", f"{p[0]:.4f}", f"{p[1]:.4f}", f"{p[2]:.4f}", f"{y:.3f}", m])


def _read_rows(path: Path, columns: tuple[str, ...]) -> list[dict[str, str]]:
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            header = tuple(reader.fieldnames or ())
            missing = [c for c in columns if c not in header]
            if missing:
                raise ConfigError(f"{path}: missing column(s) {', '.join(missing)} (expected {','.join(columns)})")
            return list(reader)
    except FileNotFoundError as err:
        raise ConfigError(f"{path}: no such file") from err


def _floats(path: Path, rows: list[dict[str, str]], col: str) -> np.ndarray:
    try:
        return np.array([float(r[col]) for r in rows], dtype=float)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"{path}: column {col}: expected numbers ({err})") from err


def read_truth(path: str | os.PathLike[str]) -> Truth:
    path = Path(path)
    rows = _read_rows(path, TRUTH_COLUMNS)
    motion = tuple(r["motion"] for r in rows)
    bad = sorted(set(motion) - set(MOTIONS))
    if bad:
        raise ConfigError(f"{path}: column motion: unknown value(s) {', '.join(bad)} (expected {'|'.join(MOTIONS)})")
    pos = np.stack([_floats(path, rows, c) for c in ("x_m", "y_m", "z_m")], axis=-1) if rows else np.zeros((0, 3))
    return Truth(_floats(path, rows, "t_s"), pos, _floats(path, rows, "yaw_deg"), motion)


def _track_row(e: Estimate) -> list[str]:
    s = e.sigma_m
    p, v = e.position_m, e.velocity_m_s
    return [
        f"{e.t_s:.6f}", f"{p[0]:.4f}", f"{p[1]:.4f}", f"{p[2]:.4f}",
        f"{v[0]:.4f}", f"{v[1]:.4f}", f"{v[2]:.4f}",
        f"{s[0]:.4f}", f"{s[1]:.4f}", f"{s[2]:.4f}",
        e.motion, "1" if e.los else "0", f"{e.quality:.3f}",
    ]


class TrackWriter:
    """Streams estimates to a track CSV, one row each, flushed per row (nothing lost on a crash)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self._f = open(path, "w", newline="", encoding="utf-8")
        self._w = csv.writer(self._f)
        self._w.writerow(TRACK_COLUMNS)

    def write(self, estimate: Estimate) -> None:
        self._w.writerow(_track_row(estimate))
        self._f.flush()

    def close(self) -> None:
        self._f.close()

    def __enter__(self) -> TrackWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def write_track(path: str | os.PathLike[str], estimates: Iterable[Estimate]) -> int:
    n = 0
    with TrackWriter(path) as w:
        for e in estimates:
            w.write(e)
            n += 1
    return n


def read_track(path: str | os.PathLike[str]) -> Track:
    path = Path(path)
    rows = _read_rows(path, TRACK_COLUMNS)

    def cols(names: tuple[str, str, str]) -> np.ndarray:
        return np.stack([_floats(path, rows, c) for c in names], axis=-1) if rows else np.zeros((0, 3))

    return Track(
        t_s=_floats(path, rows, "t_s"),
        position_m=cols(("x_m", "y_m", "z_m")),
        velocity_m_s=cols(("vx_m_s", "vy_m_s", "vz_m_s")),
        sigma_m=cols(("sigma_x_m", "sigma_y_m", "sigma_z_m")),
        motion=tuple(r["motion"] for r in rows),
        los=np.array([r["los"] in ("1", "true", "True") for r in rows], dtype=bool),
        quality=_floats(path, rows, "quality"),
    )
