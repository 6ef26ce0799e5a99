#!/usr/bin/env python3
"""Tracker benchmark: ms per 50 ms update and the accuracy table on the synthetic suite.

    python tools/bench_tracker.py [--seed N] [--quick]

Observations come from the test-only generator ``tests/tracking/synth.py`` (what an ideal
front end plus seeded noise would report; no audio). The seeds and the array offsets here
differ from the ones the tests were tuned on. Rows: LoS / PLoS / NLoS with one 6-mic array
on a 10 m square, a flight that climbs and turns while moving, and a warehouse-like flight
with four arrays (region A: all LoS, B: two arrays blocked, C: all blocked). Columns: mean
3-D error (m) of the default filter with and without a take-off aid, of the paper's filter
(take-off aid), and of per-window least-squares triangulation (several arrays only).
Timing: median wall time of ``Tracker.update`` on one core (set OMP/OPENBLAS threads to 1).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from aim_mav.tracking import Aids, Tracker, triangulate_observations  # noqa: E402
from aim_mav.tracking.geometry import poses_from_placements  # noqa: E402
from tests.tracking.synth import SynthRun, climbing_turning_flight, placement, square_flight, synthesize  # noqa: E402


def scenarios(seed: int) -> list[tuple[str, SynthRun, dict[str, tuple[float, float]] | None]]:
    rng = np.random.default_rng
    out = []
    one = [placement("a1", (5.5, -2.5, 0.0), yaw_deg=20.0)]
    sq = square_flight(10.0, start=(0.5, 0.5, 0.3), height_m=1.6)
    out.append(("LoS, 1 array", synthesize(sq, one, rng(seed)), None))
    plos = {"a1": [(8.0, 11.0), (20.0, 23.5), (33.0, 36.0), (44.0, 46.0)]}
    out.append(("PLoS, 1 array", synthesize(sq, one, rng(seed + 1), nlos=plos), None))
    out.append(("NLoS, 1 array", synthesize(sq, one, rng(seed + 2), nlos={"a1": [(0.0, 1e9)]}), None))
    ct = climbing_turning_flight()
    out.append(("climb+turn while moving, 1 array", synthesize(ct, one, rng(seed + 3)), None))
    four = [placement("m1", (-1.5, -1.0, 0.0)), placement("m2", (12.5, -1.5, 0.0), yaw_deg=90.0),
            placement("m3", (12.0, 12.5, 0.0), yaw_deg=180.0), placement("m4", (-1.0, 12.0, 0.0), yaw_deg=-45.0)]
    wh = {"m1": [(10.0, 18.0), (30.0, 37.0)], "m2": [(10.0, 18.0), (30.0, 37.0)], "m3": [(30.0, 37.0)],
          "m4": [(30.0, 37.0)]}
    regions = {"A": (0.0, 10.0), "B": (10.0, 18.0), "C": (30.0, 37.0)}
    out.append(("warehouse, 4 arrays", synthesize(sq, four, rng(seed + 4), nlos=wh), regions))
    return out


def run_mode(run: SynthRun, mode: str, aid: bool, stats: dict | None = None) -> tuple[np.ndarray, np.ndarray, list[float]]:
    aids = Aids(takeoff_m=tuple(float(x) for x in run.truth.pos_m[0])) if aid else Aids()
    trk = Tracker(run.arrays, run.drone, speed_of_sound_m_s=run.c_m_s, mode=mode, aids=aids)  # type: ignore[arg-type]
    t, err, ms = [], [], []
    for w, obs in enumerate(run.windows):
        t0 = time.perf_counter()
        e = trk.update(obs[0].t_s, obs)
        ms.append(1e3 * (time.perf_counter() - t0))
        if stats is not None:
            for k, a in enumerate(run.arrays):
                det, truth = trk.arrays[a.id].nlos.nlos, not run.los[w, k]
                stats["tp"] += det and truth
                stats["fp"] += det and not truth
                stats["fn"] += truth and not det
            if e is not None and run.los[w].all():
                stats["mot_n"] += 1
                stats["mot_ok"] += e.motion == run.truth.motion_at(e.t_s)
        if e is not None:
            t.append(e.t_s)
            err.append(float(np.linalg.norm(np.array(e.position_m) - run.truth.at(e.t_s))))
    return np.array(t), np.array(err), ms


def run_triangulation(run: SynthRun) -> tuple[np.ndarray, np.ndarray]:
    poses = poses_from_placements(run.arrays)
    t, err = [], []
    for w, obs in enumerate(run.windows):
        tri = triangulate_observations(poses, obs)
        if tri is None:
            continue
        te = float(np.mean(run.t_emit_s[w]))
        t.append(te)
        err.append(float(np.linalg.norm(tri.point_m - run.truth.at(te))))
    return np.array(t), np.array(err)


def fmt(x: np.ndarray) -> str:
    return f"{x.mean():7.2f}" if x.size else "    n/a"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=4242)
    ap.add_argument("--seeds", type=int, default=3, help="number of seeds (seed, seed+100, ...) averaged")
    args = ap.parse_args()
    cols = ["aim", "aim, no aid", "paper", "triangulation"]
    acc: dict[str, dict[str, list[float]]] = {}
    order: list[str] = []
    timings: dict[str, list[float]] = {}
    stats = {"tp": 0, "fp": 0, "fn": 0, "mot_n": 0, "mot_ok": 0}
    for j in range(args.seeds):
        for name, run, regions in scenarios(args.seed + 100 * j):
            res = {}
            for label, mode, aid in (("aim", "aim", True), ("aim, no aid", "aim", False), ("paper", "paper", True)):
                t, e, ms = run_mode(run, mode, aid, stats if label == "aim" else None)
                res[label] = (t, e)
                timings.setdefault(f"{mode}, {len(run.arrays)} array(s)", []).extend(ms)
            res["triangulation"] = run_triangulation(run) if len(run.arrays) > 1 else (np.zeros(0), np.zeros(0))
            rows = [(name, None)] if regions is None else [(f"{name}, region {r}", ab) for r, ab in regions.items()]
            for rname, ab in rows:
                if rname not in acc:
                    acc[rname] = {c: [] for c in cols}
                    order.append(rname)
                for c in cols:
                    t, e = res[c]
                    if ab is not None:
                        e = e[(t >= ab[0]) & (t < ab[1])]
                    if e.size:
                        acc[rname][c].append(float(e.mean()))
    print(f"mean 3-D error (m), synthetic suite, seeds {args.seed} + 100 k, k < {args.seeds} (mean over seeds; worst seed)")
    print(f"{'scenario':<42}" + "".join(f"{c:>18}" for c in cols))
    for name in order:
        cells = []
        for c in cols:
            v = acc[name][c]
            cells.append(f"{np.mean(v):7.2f} ({max(v):5.2f})" if v else "n/a")
        print(f"{name:<42}" + "".join(f"{x:>18}" for x in cells))
    print()
    p = stats["tp"] / max(stats["tp"] + stats["fp"], 1)
    r = stats["tp"] / max(stats["tp"] + stats["fn"], 1)
    print(f"aim: motion class correct on {100 * stats['mot_ok'] / max(stats['mot_n'], 1):.1f} % of LoS frames; "
          f"NLoS detection precision {p:.2f}, recall {r:.2f} (all arrays, all scenarios)")
    print()
    print("ms per 50 ms update (median / 95th percentile), one core")
    for k, v in timings.items():
        print(f"  {k:<24} {np.median(v):6.3f} / {np.percentile(v, 95):6.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
