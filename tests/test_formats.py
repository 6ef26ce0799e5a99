"""Truth and track CSV: exact column contracts and write-then-read round trips."""

from __future__ import annotations

import numpy as np
import pytest

from aim_mav.errors import ConfigError
from aim_mav.formats import TRACK_COLUMNS, TRUTH_COLUMNS, read_track, read_truth, write_track, write_truth
from aim_mav.records import Estimate


def test_truth_round_trip(tmp_path, rng) -> None:
    t = np.arange(0, 2, 0.05)
    pos = rng.normal(size=(t.size, 3))
    yaw = rng.uniform(-180, 180, t.size)
    motion = ["hover"] * 10 + ["horizontal"] * 10 + ["yaw"] * 10 + ["vertical"] * 10
    write_truth(tmp_path / "truth.csv", t, pos, yaw, motion)
    assert (tmp_path / "truth.csv").read_text().splitlines()[0] == ",".join(TRUTH_COLUMNS)
    truth = read_truth(tmp_path / "truth.csv")
    assert np.allclose(truth.position_m, pos, atol=1e-4) and truth.motion == tuple(motion)
    assert np.allclose(truth.position_at(0.025), (pos[0] + pos[1]) / 2, atol=1e-4)


def test_track_round_trip(tmp_path, rng) -> None:
    cov = np.diag([0.04, 0.09, 0.16, 0.01, 0.01, 0.01])
    est = [
        Estimate(t_s=0.05 * i, position_m=tuple(rng.normal(size=3)), velocity_m_s=(0.1, 0.2, -0.3),
                 covariance=cov, motion="horizontal", los=bool(i % 2), quality=0.5)
        for i in range(20)
    ]
    assert write_track(tmp_path / "track.csv", est) == 20
    assert (tmp_path / "track.csv").read_text().splitlines()[0] == ",".join(TRACK_COLUMNS)
    tr = read_track(tmp_path / "track.csv")
    assert np.allclose(tr.position_m, [e.position_m for e in est], atol=1e-4)
    assert np.allclose(tr.sigma_m, [[0.2, 0.3, 0.4]] * 20, atol=1e-4)
    assert list(tr.los) == [e.los for e in est]


def test_truth_with_missing_column_is_rejected(tmp_path) -> None:
    (tmp_path / "truth.csv").write_text("t_s,x_m,y_m,z_m,motion\n0,0,0,0,hover\n")
    with pytest.raises(ConfigError, match=r"missing column\(s\) yaw_deg"):
        read_truth(tmp_path / "truth.csv")


def test_truth_with_unknown_motion_is_rejected(tmp_path) -> None:
    (tmp_path / "truth.csv").write_text("t_s,x_m,y_m,z_m,yaw_deg,motion\n0,0,0,0,0,loop\n")
    with pytest.raises(ConfigError, match=r"unknown value\(s\) loop"):
        read_truth(tmp_path / "truth.csv")
