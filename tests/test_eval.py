"""Evaluation: metrics on synthesized truth, the suite's table on the smoke suite."""

from __future__ import annotations

import numpy as np
import pytest

from aim_mav.cli import main
from aim_mav.eval.metrics import (CHI2_3DOF_95, detection_scores, ellipsoid_coverage, error_stats, motion_accuracy,
                                  position_errors_m, settled_motion_mask)
from aim_mav.eval.suite import PAPER_SUITE, recording_dir
from aim_mav.formats import Truth
from aim_mav.sim import load_scenario


def test_position_error_interpolates_truth_at_estimate_time() -> None:
    truth = Truth(np.array([0.0, 1.0]), np.array([[0.0, 0, 0], [1.0, 0, 0]]), np.zeros(2), ("hover", "hover"))
    err = position_errors_m(np.array([0.5]), np.array([[0.5, 3.0, 4.0]]), truth)
    assert abs(err[0] - 5.0) < 1e-12
    s = error_stats(np.array([1.0, 2.0, 3.0, np.nan]))
    assert s.n == 3 and abs(s.mean_m - 2.0) < 1e-12 and abs(s.median_m - 2.0) < 1e-12


def test_motion_accuracy_and_detection_scores() -> None:
    assert motion_accuracy(["hover", "yaw", "yaw"], ["hover", "yaw", "hover"]) == pytest.approx(2 / 3)
    assert motion_accuracy(["hover", "yaw"], ["hover", "hover"], np.array([True, False])) == 1.0
    p, r = detection_scores(np.array([1, 1, 0, 0], bool), np.array([1, 0, 1, 0], bool))
    assert p == 0.5 and r == 0.5
    with pytest.raises(ValueError, match="unknown motion"):
        motion_accuracy(["loop"], ["hover"])


def test_every_paper_experiment_names_a_scenario_that_loads() -> None:
    for scenario in sorted({e.scenario for e in PAPER_SUITE}):
        assert load_scenario(scenario).drone.name == "dji_mini2"


def test_evaluate_smoke_writes_report(tmp_path, capsys) -> None:
    assert main(["evaluate", "--suite", "smoke", "-o", str(tmp_path), "--workers", "1"]) == 0
    report = (tmp_path / "report.md").read_text()
    assert "| figure | experiment | paper (m) | paper mode (m) | default mode (m) |" in report
    row = next(line for line in report.splitlines() if line.startswith("| demo |"))
    cells = [c.strip() for c in row.split("|")]
    assert float(cells[4]) > 0 and float(cells[5]) > 0   # both modes produced errors
    assert (tmp_path / "cdf.png").stat().st_size > 1000


def test_a_render_is_reused_only_for_the_same_seed_and_shift(tmp_path) -> None:
    dirs = {recording_dir(tmp_path, "paper_demo", seed, off)
            for seed, off in [(0, (0, 0, 0)), (7, (0, 0, 0)), (7, (0.6, -0.4, 0.0)), (7, (0.6, 0.4, 0.0))]}
    assert len(dirs) == 4
    assert recording_dir(tmp_path, "paper_demo", 0, (0.0, 0.0, 0.0)).name == "paper_demo_seed0"


def test_the_detection_table_says_how_often_a_los_array_is_reported_nlos() -> None:
    from aim_mav.eval.report import _detection_table
    from aim_mav.eval.suite import ExperimentResult

    exp = PAPER_SUITE[0]
    no_nlos = ExperimentResult(exp, {}, {}, motion_accuracy_los=0.9, motion_accuracy_settled=0.95, nlos_precision=0.0,
                               nlos_recall=float("nan"), false_nlos=0.036, covered_95=0.93, rtf=12.0)
    row = _detection_table([no_nlos]).splitlines()[2]
    cells = [c.strip() for c in row.split("|")]
    # no NLoS in the truth: a precision of 0 says nothing; the false share does
    assert cells[2:8] == ["90 %", "95 %", "n/a", "n/a", "3.6 %", "93 %"], row


def test_ellipsoid_coverage_is_95_percent_for_an_honest_covariance_and_less_for_an_overconfident_one() -> None:
    from aim_mav.records import Estimate

    rng = np.random.default_rng(20261217)
    n = 4000
    truth = Truth(np.array([0.0, 100.0]), np.array([[0.0, 0, 1.5], [10.0, 0, 1.5]]), np.zeros(2), ("hover", "hover"))
    a = rng.normal(size=(3, 3))
    cov = a @ a.T * 0.05 + np.eye(3) * 0.01             # correlated, 0.1-0.6 m
    t = np.linspace(1.0, 99.0, n)
    err = rng.multivariate_normal(np.zeros(3), cov, size=n)

    def estimates(scale: float, status: str = "coasting"):
        c6 = np.eye(6)
        c6[:3, :3] = cov * scale
        return [Estimate(float(ti), tuple(truth.position_at(np.array([ti]))[0] + ei), (0.0, 0.0, 0.0), c6,
                         "hover", True, 1.0, status) for ti, ei in zip(t, err)]

    honest = ellipsoid_coverage(estimates(1.0), truth)
    assert abs(honest - 0.95) < 0.015                     # binomial sd 0.0034 at n = 4000
    assert ellipsoid_coverage(estimates(0.1), truth) < 0.3   # claims 3.2x less than it knows: ~0.15
    assert np.isnan(ellipsoid_coverage(estimates(1.0, "lost"), truth))   # lost estimates do not count


def test_the_written_out_chi_square_quantile_is_scipys() -> None:
    from scipy.stats import chi2

    assert CHI2_3DOF_95 == pytest.approx(chi2.ppf(0.95, 3), rel=1e-12)


def test_settled_motion_leaves_out_only_the_slow_ends_of_a_move() -> None:
    """A leg that eases in (x = t^3 / 3 for 1 s after a 1 s hover, then 1 m/s): the frames
    labelled horizontal while slower than 0.1 m/s are left out; hovers and the leg at speed stay."""
    t = np.round(np.arange(0.0, 4.0, 0.01), 6)
    x = np.where(t < 1.0, 0.0, np.where(t < 2.0, (t - 1.0) ** 3 / 3, 1 / 3 + (t - 2.0)))  # hover 1 s, then the leg
    motion = np.where(t < 1.0, "hover", "horizontal")
    truth = Truth(t_s=t, position_m=np.stack([x, np.zeros_like(t), np.ones_like(t)], axis=1),
                  yaw_deg=np.zeros_like(t), motion=tuple(str(m) for m in motion))
    keep = settled_motion_mask(truth, t)
    assert keep[t < 1.0].all()                                    # hover
    slow = (t >= 1.0) & (t < 2.0) & ((t - 1.0) ** 2 < 0.1 - 0.02)  # speed (t - 1)^2 below 0.1 m/s, less a step
    assert not keep[slow].any() and slow.sum() > 25
    assert keep[(t >= 1.0) & ((t - 1.0) ** 2 > 0.1 + 0.02)].all()
