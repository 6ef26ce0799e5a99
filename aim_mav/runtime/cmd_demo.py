"""``aim-mav demo``: the whole job on the embedded default scenario, no hardware needed.

Renders ``params/scenarios/default.yaml`` with the acoustic flight simulator into
``OUT_DIR`` (default ``aim-demo/``) and summarises the recording: what was flown, how
loud the drone is at each array, and where the files are.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

import numpy as np

DEFAULT_SCENARIO = "default"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-o", "--out", default="aim-demo", metavar="OUT_DIR", help="output folder (default: aim-demo)")
    parser.add_argument("--scenario", default=DEFAULT_SCENARIO, help="scenario name or path (default: the embedded default)")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the render")


def _progress(label: str):
    last = [-1]

    def show(frac: float) -> None:
        pct = int(frac * 100)
        if pct != last[0]:
            last[0] = pct
            print(f"\r{label}: {pct:3d}%", end="", file=sys.stderr, flush=True)

    return show


def summarise_recording(manifest_path: Path) -> list[str]:
    """Lines describing a rendered recording: duration, motions flown, level per array."""
    from aim_mav.audio import open_recording
    from aim_mav.formats import read_truth

    rec = open_recording(manifest_path)
    m = rec.manifest
    lines = [f"recording {manifest_path} ({rec.duration_s:.1f} s at {m.sample_rate_hz} Hz, "
             f"drone {m.drone.name if m.drone else 'unknown'})"]
    if m.truth_csv is not None:
        truth = read_truth(m.truth_csv)
        dt = np.diff(truth.t_s, append=truth.t_s[-1])
        share = Counter()
        for motion, d in zip(truth.motion, dt):
            share[motion] += float(d)
        path_m = float(np.linalg.norm(np.diff(truth.position_m, axis=0), axis=1).sum())
        lines.append("flown: " + ", ".join(f"{k} {v:.1f} s" for k, v in share.most_common())
                     + f"; path length {path_m:.1f} m, height {truth.position_m[:, 2].min():.1f}"
                     f"-{truth.position_m[:, 2].max():.1f} m")
    for a in m.arrays:
        x = rec.read_array(a.id)
        rms = float(np.sqrt(np.mean(x**2)))
        unit = "dB SPL" if m.units == "pascal" else "dBFS"
        ref = 20e-6 if m.units == "pascal" else 1.0
        lines.append(f"array {a.id} ({a.placement.geometry.name} at {list(a.placement.position_m)}): "
                     f"{20 * np.log10(max(rms, 1e-12) / ref):.1f} {unit} mean level")
    return lines


def run(args: argparse.Namespace) -> int:
    from aim_mav.sim import load_scenario, render

    out = Path(args.out)
    scenario = load_scenario(args.scenario)
    manifest = render(scenario, out, seed=args.seed, progress=_progress(f"simulating {scenario.name}"))
    print(file=sys.stderr)
    for line in summarise_recording(manifest):
        print(line)
    return 0
