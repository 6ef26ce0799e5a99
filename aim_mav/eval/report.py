"""The evaluation report: one markdown table (rows = the paper's figures) and CDF plots."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from aim_mav.eval.suite import REPORT_OFFSET_M, ExperimentResult

__all__ = ["write_report", "report_table", "plot_cdfs"]


def _cell(res: ExperimentResult, mode: str) -> str:
    s = res.modes.get(mode)
    if s is None or s.n == 0:
        return "n/a"
    return f"{s.mean_m:.2f}"


def _verdict(res: ExperimentResult) -> str:
    bar = res.experiment.target_m
    s = res.modes.get("aim")
    if bar is None or s is None or s.n == 0:
        return ""
    return f"≤ {bar:.1f}: {'met' if s.mean_m <= bar else 'NOT met'}"


def report_table(results: Sequence[ExperimentResult]) -> str:
    """Markdown table of mean 3-D errors (m): the paper, paper mode, default mode, triangulation."""
    lines = [
        "| figure | experiment | paper (m) | paper mode (m) | default mode (m) | triangulation (m) | bar | paper's baselines |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        e = r.experiment
        paper = f"{e.paper_m:.2f}" if e.paper_m is not None else "–"
        lines.append(
            f"| {e.figure} | {e.label} | {paper} | {_cell(r, 'paper')} | {_cell(r, 'aim')} | "
            f"{_cell(r, 'triangulation')} | {_verdict(r)} | {e.paper_note} |"
        )
    return "\n".join(lines)


def _number(v: float, *, pct: int | None = None) -> str:
    """``v`` to 2 decimals, or as a percentage with ``pct`` decimals; n/a if not finite."""
    if not np.isfinite(v):
        return "n/a"
    return f"{v:.2f}" if pct is None else f"{100 * v:.{pct}f} %"


def _detection_table(results: Sequence[ExperimentResult]) -> str:
    lines = ["| experiment | motion class correct (LoS frames) | ... of them hovering or moving >= 0.1 m/s | "
             "NLoS precision | NLoS recall | LoS array-windows reported NLoS | "
             "errors inside the reported 95 % ellipsoid | real-time factor |",
             "|---|---|---|---|---|---|---|---|"]
    seen = set()
    for r in results:
        if r.experiment.scenario in seen or r.experiment.ablation:
            continue
        seen.add(r.experiment.scenario)
        # (no NLoS in the truth: any NLoS report makes the precision 0, which says less than
        # the share of LoS windows reported NLoS beside it)
        precision = r.nlos_precision if np.isfinite(r.nlos_recall) else float("nan")
        lines.append(f"| {r.experiment.label} | {_number(r.motion_accuracy_los, pct=0)} | "
                     f"{_number(r.motion_accuracy_settled, pct=0)} | {_number(precision)} | "
                     f"{_number(r.nlos_recall)} | {_number(r.false_nlos, pct=1)} | {_number(r.covered_95, pct=0)} | "
                     f"{_number(r.rtf)}× |")
    return "\n".join(lines)


def plot_cdfs(results: Sequence[ExperimentResult], path: str | os.PathLike[str]) -> None:
    """Error CDF per experiment (default mode solid, paper mode dashed, triangulation dotted)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in results if r.errors_m]
    n = len(rows)
    cols = min(4, max(n, 1))
    nr = int(np.ceil(n / cols)) if n else 1
    fig, axes = plt.subplots(nr, cols, figsize=(4 * cols, 3 * nr), squeeze=False)
    style = {"aim": ("-", "default"), "paper": ("--", "paper mode"), "triangulation": (":", "triangulation")}
    for ax, r in zip(axes.ravel(), rows):
        for mode, err in r.errors_m.items():
            if err.size == 0:
                continue
            e = np.sort(err)
            ls, label = style.get(mode, ("-", mode))
            ax.plot(e, np.arange(1, e.size + 1) / e.size, ls, label=label)
        ax.set_title(f"{r.experiment.figure}: {r.experiment.label}", fontsize=8)
        ax.set_xlabel("3-D error (m)", fontsize=8)
        ax.set_ylim(0, 1)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write_report(results: Sequence[ExperimentResult], out_dir: str | os.PathLike[str], *, seed: int,
                 offset_m: Sequence[float], title: str = "aim-mav evaluation") -> Path:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    plot_cdfs(results, out / "cdf.png")
    notes = []
    for r in results:
        for n in r.notes:
            notes.append(f"- {r.experiment.figure} {r.experiment.label}: {n}")
    text = "\n\n".join([
        f"# {title}",
        f"Simulated recordings rendered with seed {seed} and trajectories shifted by {list(offset_m)} m. "
        f"The tracker's defaults were tuned on seeds 0-6 and 8-13, unshifted and shifted (the climb and turn "
        f"flights also by {list(REPORT_OFFSET_M)} m), never on seed 7 (`aim-mav evaluate --offset` reports "
        "another shift). Mean 3-D "
        "error over every estimate of the flight (or of the warehouse region), truth taken at the "
        "estimate's emission time.",
        "## Mean 3-D error",
        report_table(results),
        "## Motion classes, NLoS detection, covariance, speed",
        "Default mode. The ellipsoid column: the share of the estimates not reported lost whose error "
        "lies inside their own reported 95 % position ellipsoid (0.95 when the covariance is honest). "
        "A planned move is labelled from its first sample, but the drone eases into and out of it: the third "
        "column leaves out the frames labelled moving while the drone is slower than 0.1 m/s (a motion no DoA "
        "or BPF tells from a hover at metres' range); the second, over every LoS frame, is the figure asked for.",
        _detection_table(results),
        "![error CDFs](cdf.png)",
        "## Notes from the tracker",
        "\n".join(dict.fromkeys(notes)) or "none",
    ])
    (out / "report.md").write_text(text + "\n", encoding="utf-8")
    return out / "report.md"
