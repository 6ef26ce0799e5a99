"""The paper's experiment suite (Sec. 6-7) on simulated recordings.

Each :class:`Experiment` names a scenario under ``params/scenarios/``, the paper figure it
reproduces and the paper's number. :func:`run_suite` renders every scenario with a
*reporting* seed and a trajectory offset that differ from the ones the tracker was tuned
on (``TUNING_SEED`` / zero offset), tracks it in the paper's mode and our default mode,
adds least-squares triangulation where several arrays hear the drone, and returns one
:class:`ExperimentResult` per row of the report.

Errors are the paper's metric: mean 3-D distance between estimate and truth at the
estimate's (emission) time, over every estimate of the flight (or of a warehouse region).
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from aim_mav.blas import single_threaded_blas
from aim_mav.eval.metrics import (
    ErrorStats,
    detection_scores,
    ellipsoid_coverage,
    error_stats,
    estimate_errors_m,
    motion_accuracy,
    position_errors_m,
    settled_motion_mask,
)

__all__ = [
    "Experiment",
    "ExperimentResult",
    "PAPER_SUITE",
    "SMOKE_SUITE",
    "TUNING_SEED",
    "REPORT_SEED",
    "run_scenario",
    "progress_stderr",
    "run_suite",
    "los_truth",
]

TUNING_SEED = 0                       # seed the tracker's defaults were tuned on
REPORT_SEED = 7                       # seed the report is rendered with
REPORT_OFFSET_M = (0.6, -0.4, 0.0)    # trajectories shifted between tuning and reporting

# Warehouse regions of params/sites/warehouse_fig18_*.yaml (paper Fig. 18).
REGIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "A": lambda p: p[:, 0] < 10.0,
    "B": lambda p: (p[:, 0] >= 10.0) & (p[:, 0] < 20.0),
    "C": lambda p: (p[:, 0] >= 21.0) & (p[:, 1] < 16.5),
}


@dataclass(frozen=True)
class Experiment:
    """One row of the report."""

    figure: str                       # "Fig. 12(a)"
    label: str                        # "10 m square, LoS"
    scenario: str                     # path under params/scenarios, without .yaml
    paper_m: float | None = None      # the paper's mean error for AIM
    paper_note: str = ""              # the paper's other figures (baselines) for this row
    target_m: float | None = None     # the bar our default mode must meet (issue 4)
    region: str | None = None         # restrict errors to a warehouse region
    ablation: str | None = None       # Fig. 17: raw | iqr | kalman | both (paper mode)

    @property
    def key(self) -> str:
        return self.scenario.replace("/", "_")


def _square(size: str, los: str, figure: str, paper: float | None, note: str = "", target: float | None = None) -> Experiment:
    return Experiment(figure, f"{int(size)} m square, {los}", f"paper/square_{size}m_{los.lower()}", paper, note, target)


PAPER_SUITE: tuple[Experiment, ...] = (
    _square("10", "LoS", "Fig. 12(a)", 1.43, "LinkTrack 0.37 m, OptiTrack 0.03 m", 0.5),
    _square("10", "PLoS", "Fig. 12(b)", 1.89, "LinkTrack ~3.5 m (AIM 46 % lower)", 0.8),
    _square("10", "NLoS", "Fig. 12(d)", 2.08, "LinkTrack ~4 m; OptiTrack no output", 1.0),
    Experiment("beyond", "climb/descend while moving, LoS", "paper/climb_while_moving", None,
               "not in Table 1", 0.5),
    Experiment("beyond", "turn while moving, LoS", "paper/turn_while_moving", None, "not in Table 1", 0.5),
    _square("05", "LoS", "Fig. 14", 0.95),
    _square("05", "PLoS", "Fig. 14", 1.52),
    _square("15", "LoS", "Fig. 14", None, "paper: > 2 m"),
    _square("15", "PLoS", "Fig. 14", None, "paper: > 2 m"),
    Experiment("Fig. 15", "velocity sweep 0.5-3 m/s", "paper/velocity_sweep", None,
               "paper: horizontal error falls as speed rises; vertical flat"),
    Experiment("Fig. 16", "4-mic array, LoS", "paper/square_10m_los_4mic", 1.77, "6-mic 1.43 m"),
    Experiment("Fig. 16", "4-mic array, PLoS", "paper/square_10m_plos_4mic", 2.16, "6-mic 1.89 m"),
    Experiment("Fig. 17", "raw measurements (no IQR, no Kalman)", "paper/square_10m_los", 3.19, ablation="raw"),
    Experiment("Fig. 17", "IQR only", "paper/square_10m_los", None, "paper: between raw and both", ablation="iqr"),
    Experiment("Fig. 17", "Kalman only", "paper/square_10m_los", None, "paper: below IQR only", ablation="kalman"),
    Experiment("Fig. 17", "IQR + Kalman", "paper/square_10m_los", 1.43, "55 % below raw", ablation="both"),
    Experiment("Fig. 21", "warehouse, 4 arrays, region A", "paper/warehouse_4arrays", 0.46, "triangulation 0.85 m",
               0.3, region="A"),
    Experiment("Fig. 21", "warehouse, 4 arrays, region B", "paper/warehouse_4arrays", None,
               "triangulation > 5 m; AIM unaffected", 0.5, region="B"),
    Experiment("Fig. 21", "warehouse, 4 arrays, region C", "paper/warehouse_4arrays", None,
               "triangulation > 5 m; AIM unaffected", 0.5, region="C"),
    Experiment("Fig. 20", "warehouse, 3 arrays, region C (dead zone)", "paper/warehouse_3arrays", None,
               "NLoS from every array", region="C"),
    Experiment("Fig. 22", "3 arrays in a line, d = 5 m", "paper/line_d5", None, "paper: stable with range"),
    Experiment("Fig. 22", "3 arrays in a line, d = 10 m", "paper/line_d10", None, "paper: slightly higher"),
    Experiment("Fig. 22", "3 arrays in a line, d = 20 m", "paper/line_d20", None, "paper: much higher (2x range)"),
    *(
        Experiment("Fig. 13", f"noise {f} Hz at {db} dB, 2 m from the array", f"paper/noise_{f}hz_{db}db", None,
                   "paper: error grows with frequency and level")
        for f in (300, 600, 900) for db in (50, 55, 60, 65)
    ),
    Experiment("Sec. 6.3", "speech 2 m from the array", "paper/speech_interferer", None, "paper: robust"),
)

SMOKE_SUITE: tuple[Experiment, ...] = (
    Experiment("demo", "default scenario", "default", None, "the demo's flight"),
)


@dataclass(eq=False)
class ExperimentResult:
    experiment: Experiment
    modes: dict[str, ErrorStats]                  # "paper", "aim", "triangulation"
    errors_m: dict[str, np.ndarray] = field(repr=False)
    motion_accuracy_los: float = float("nan")     # default mode, LoS frames
    motion_accuracy_settled: float = float("nan")  # ... of them, those hovering or moving >= 0.1 m/s
    nlos_precision: float = float("nan")
    nlos_recall: float = float("nan")
    false_nlos: float = float("nan")              # share of truly LoS array-windows reported NLoS
    covered_95: float = float("nan")              # default mode: errors inside the reported 95 % ellipsoid
    rtf: float = float("nan")                     # audio seconds tracked per wall second (default mode)
    notes: tuple[str, ...] = ()


def _shifted(scn, offset_m: Sequence[float]):
    off = np.asarray(offset_m, dtype=float)
    if not off.any():
        return scn
    shift = lambda p: None if p is None else tuple(float(v) for v in np.asarray(p, float) + off)  # noqa: E731
    route = None if scn.route_m is None else np.asarray(scn.route_m, float) + off
    return dataclasses.replace(scn, start_m=shift(scn.start_m), takeoff_m=shift(scn.takeoff_m), route_m=route)


def los_truth(site, truth_t_s: np.ndarray, truth_pos_m: np.ndarray, array_id: str) -> np.ndarray:
    """True where the straight line drone -> array centre is free of every obstacle."""
    from aim_mav.sim import leg_detour

    a = next(x for x in site.arrays if x.id == array_id)
    q = np.broadcast_to(np.asarray(a.position_m, float), truth_pos_m.shape)
    free = np.ones(len(truth_t_s), bool)
    floor = site.room.min_m[2] if site.room is not None else None
    for box in site.obstacles:
        blocked, _, _ = leg_detour(truth_pos_m, q, box, floor_z_m=floor)
        free &= ~blocked
    return free


def _ablation_config(kind: str):
    from aim_mav.tracking import TrackerConfig

    names = {f.name for f in dataclasses.fields(TrackerConfig)}
    if not {"use_iqr", "use_kalman"} <= names:
        return None
    return TrackerConfig(use_iqr=kind in ("iqr", "both"), use_kalman=kind in ("kalman", "both"))


def _track(rec, drone, mode: str, config=None):
    """(estimates, observations, LoS per array after each estimate, tracker) for one recording."""
    from aim_mav.runtime.pipeline import iter_track

    obs: list = []
    trackers: list = []
    ests, los = [], []
    for e in iter_track(rec, drone, mode=mode, config=config, sink=obs, tracker_out=trackers):  # type: ignore[arg-type]
        ests.append(e)
        los.append(trackers[0].los_by_array())
    return ests, obs, los, trackers[0]


def _errors(ests, truth, region: str | None) -> np.ndarray:
    err = estimate_errors_m(ests, truth)
    if region is not None and err.size:
        err = err[REGIONS[region](truth.position_at(np.array([e.t_s for e in ests])))]
    return err


@dataclass(eq=False)
class _Run:
    """One tracker run over a recording, with what the rows need from it."""

    estimates: list
    observations: list
    los_by_array: list
    summary_notes: tuple[str, ...]
    rtf: float


def _triangulation_errors(rec, obs, truth, region: str | None) -> tuple[np.ndarray, float]:
    from aim_mav.tracking import triangulate_observations
    from aim_mav.tracking.geometry import poses_from_placements

    m = rec.manifest
    poses = poses_from_placements([a.placement for a in m.arrays])
    centres = np.array([a.placement.position_m for a in m.arrays], dtype=float)
    tri_t, tri_p = [], []
    for t_s, o in obs:
        tri = triangulate_observations(poses, o)
        if tri is not None:
            range_m = float(np.min(np.linalg.norm(centres - tri.position_m, axis=1)))
            tri_t.append(t_s - range_m / m.speed_of_sound_m_s)
            tri_p.append(tri.position_m)
    if not tri_t:
        return np.zeros(0), 0.0
    err = position_errors_m(np.array(tri_t), np.array(tri_p), truth)
    if region is not None:
        err = err[REGIONS[region](truth.position_at(np.array(tri_t)))]
    return err, len(tri_t) / max(len(obs), 1)


def _row(exp: Experiment, runs: dict[tuple[str, str | None], _Run], rec, site, truth, notes: list[str]) -> ExperimentResult:
    stats: dict[str, ErrorStats] = {}
    errors: dict[str, np.ndarray] = {}
    extra: dict[str, float] = {}
    keys = [("paper", exp.ablation)] if exp.ablation else [("paper", None), ("aim", None)]
    for key in keys:
        run = runs.get(key)
        if run is None:
            continue
        errors[key[0]] = _errors(run.estimates, truth, exp.region)
        stats[key[0]] = error_stats(errors[key[0]])
    aim = runs.get(("aim", None))
    if aim is not None and not exp.ablation:
        extra["rtf"] = aim.rtf
        tt = np.array([e.t_s for e in aim.estimates])
        if len(tt):
            pos = truth.position_at(tt)
            los_true = {a.id: los_truth(site, tt, pos, a.id) for a in rec.manifest.arrays}
            any_los = np.any(np.stack(list(los_true.values())), axis=0)
            predicted, labels = [e.motion for e in aim.estimates], truth.motion_at(tt)
            extra["motion"] = motion_accuracy(predicted, labels, any_los)
            extra["motion_settled"] = motion_accuracy(predicted, labels, any_los & settled_motion_mask(truth, tt))
            extra["cover"] = ellipsoid_coverage(aim.estimates, truth)
            if aim.los_by_array:
                ids = list(los_true)
                pred = np.array([[not d[a] for a in ids] for d in aim.los_by_array]).ravel()
                true_nlos = np.stack([~los_true[a] for a in ids], axis=1).ravel()
                extra["p"], extra["r"] = detection_scores(pred, true_nlos)
                if (~true_nlos).any():
                    extra["fp"] = float(np.mean(pred[~true_nlos]))
        notes = notes + list(aim.summary_notes)
        if len(rec.manifest.arrays) >= 2:
            err, frac = _triangulation_errors(rec, aim.observations, truth, exp.region)
            if err.size:
                errors["triangulation"] = err
                stats["triangulation"] = error_stats(err)
            if frac < 0.99:
                notes.append(f"triangulation had two usable bearings in {100 * frac:.0f} % of windows")
    return ExperimentResult(
        exp, stats, errors,
        motion_accuracy_los=extra.get("motion", float("nan")),
        motion_accuracy_settled=extra.get("motion_settled", float("nan")),
        nlos_precision=extra.get("p", float("nan")),
        nlos_recall=extra.get("r", float("nan")),
        false_nlos=extra.get("fp", float("nan")),
        covered_95=extra.get("cover", float("nan")),
        rtf=extra.get("rtf", float("nan")),
        notes=tuple(dict.fromkeys(notes)),
    )


def recording_dir(out_dir: str | os.PathLike[str], key: str, seed: int, offset_m: Sequence[float]) -> Path:
    """Where a scenario's render lives in a report folder. A render found there is reused,
    so the name holds everything it was rendered from: scenario, seed and shift."""
    shift = "_shift" + "_".join(f"{float(v):g}" for v in offset_m) if np.any(offset_m) else ""
    return Path(out_dir) / "recordings" / f"{key}_seed{seed}{shift}"


def run_scenario(experiments: Sequence[Experiment], out_dir: str | os.PathLike[str], *, seed: int = REPORT_SEED,
                 offset_m: Sequence[float] = REPORT_OFFSET_M) -> list[ExperimentResult]:
    """Render one scenario once, run every tracker configuration its rows need, score each row."""
    from aim_mav.audio import open_recording
    from aim_mav.formats import read_truth
    from aim_mav.sim import load_scenario, render

    scenario = experiments[0].scenario
    if any(e.scenario != scenario for e in experiments):
        raise ValueError("run_scenario: all experiments must share one scenario")
    scn = _shifted(load_scenario(scenario), offset_m)
    rec_dir = recording_dir(out_dir, experiments[0].key, seed, offset_m)
    if not (rec_dir / "manifest.yaml").is_file():
        render(scn, rec_dir, seed=seed)
    rec = open_recording(rec_dir / "manifest.yaml")
    truth = read_truth(rec.manifest.truth_csv)
    notes: list[str] = []
    runs: dict[tuple[str, str | None], _Run] = {}
    wanted = dict.fromkeys(k for e in experiments
                           for k in ([("paper", e.ablation)] if e.ablation else [("paper", None), ("aim", None)]))
    for mode, ablation in wanted:
        config = None
        if ablation is not None:
            config = _ablation_config(ablation)
            if config is None:
                notes.append("the tracker has no IQR/Kalman switches: ablation rows not run")
                continue
        t0 = time.perf_counter()
        ests, obs, los, tracker = _track(rec, rec.manifest.drone, mode, config)
        rtf = rec.duration_s / max(time.perf_counter() - t0, 1e-9)
        runs[(mode, ablation)] = _Run(ests, obs, los, tuple(tracker.summary().notes), rtf)
    return [_row(e, runs, rec, scn.site, truth, notes) for e in experiments]


def _run_group(args):
    exps, out_dir, seed, offset = args
    return run_scenario(exps, out_dir, seed=seed, offset_m=offset)


def run_suite(experiments: Sequence[Experiment], out_dir: str | os.PathLike[str], *, seed: int = REPORT_SEED,
              offset_m: Sequence[float] = REPORT_OFFSET_M, workers: int = 1,
              progress: Callable[[int, int, str], None] | None = None) -> list[ExperimentResult]:
    """Run experiments grouped by scenario (``workers`` processes); results in the order given."""
    groups: dict[str, list[Experiment]] = {}
    for e in experiments:
        groups.setdefault(e.scenario, []).append(e)
    jobs = [(tuple(g), str(out_dir), seed, tuple(offset_m)) for g in groups.values()]
    by_exp: dict[int, ExperimentResult] = {}

    def collect(i: int, res: list[ExperimentResult]) -> None:
        if progress:
            progress(i, len(jobs), jobs[i][0][0].scenario)
        for r in res:
            by_exp[id(r.experiment)] = r

    if workers <= 1:
        for i, job in enumerate(jobs):
            collect(i, _run_group(job))
    else:
        with ProcessPoolExecutor(max_workers=workers, initializer=single_threaded_blas) as pool:
            for i, res in enumerate(pool.map(_run_group, jobs)):
                collect(i, res)
    # results crossing a process boundary are copies: match them back by value
    out = []
    for e in experiments:
        match = by_exp.get(id(e)) or next(r for r in by_exp.values() if r.experiment == e)
        out.append(match)
    return out


def progress_stderr(i: int, n: int, scenario: str) -> None:
    print(f"[{i + 1}/{n}] {scenario}", file=sys.stderr, flush=True)
