#!/usr/bin/env python3
"""Benchmark the drone identifier: speed per second of audio on one core, and accuracy.

Speed (target: <= 2 ms of compute per second of audio, one thread): for clip lengths of
1, 3 and 10 s of a simulator render of a drone the model knows (so that the answer names
it and the physics check, aim_mav.identify.bpfcheck, runs too), the median over repeats
of MFCC features, ONNX inference, the BPF check alone and the whole
``Identifier.identify`` call; per second of audio both as elapsed (wall) time and as the
thread's CPU time (``time.thread_time``: what the call costs, without the waiting for a
core that a busy shared machine adds to long calls). Accuracy (``--accuracy``):
held-out simulator renders of every profile the model knows (seeds disjoint from the
training tool's), and renders of profiles it was not trained on (``--absent``, with a
model trained with ``--exclude``), printed as a confusion matrix and the share of
"unknown" answers.

    python tools/bench_identify.py                      # speed of the shipped model
    python tools/bench_identify.py --accuracy --renders 20
    python tools/bench_identify.py --model /tmp/m/identifier.onnx --accuracy --absent dji_spark
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")   # one core, as the target says

import numpy as np  # noqa: E402

from aim_mav.identify import Identifier  # noqa: E402
from aim_mav.identify.features import clip_features  # noqa: E402


def _median_ms(fn, repeats: int, clock=time.perf_counter) -> float:
    fn()  # warm up
    times = []
    for _ in range(repeats):
        t = clock()
        fn()
        times.append(clock() - t)
    return 1e3 * statistics.median(times)


def _speed_clip(ident: Identifier, duration_s: float) -> tuple[np.ndarray, str]:
    """A render of the first drone class the model knows (a 330 Hz tone without aim_mav.sim)."""
    from aim_mav.identify.dataset import BACKGROUND

    fs = ident.spec.sample_rate_hz
    known = [c for c in ident.classes if c != BACKGROUND]
    try:
        from aim_mav.config import load_drone
        from aim_mav.identify.simdata import render_sim_clip

        return render_sim_clip(load_drone(known[0]), 1, duration_s=duration_s, sample_rate_hz=fs), known[0]
    except Exception:  # a model of the user's own classes, or no simulator: a plain tone
        t = np.arange(int(duration_s * fs)) / fs
        return 0.1 * np.sin(2 * np.pi * 330.0 * t) + 0.01 * np.random.default_rng(0).standard_normal(t.size), "330 Hz tone"


def bench_speed(ident: Identifier, *, repeats: int) -> None:
    fs = ident.spec.sample_rate_hz
    long_x, what = _speed_clip(ident, 10.0)
    print(f"speed, one thread, median of {repeats} (model {ident.path.name}, {len(ident.classes)} classes; clip: {what})")
    print("wall: elapsed time (includes waiting for the CPU on a shared machine); cpu: this thread's CPU time")
    print(f"{'clip_s':>7} {'windows':>8} {'mfcc_ms':>9} {'onnx_ms':>9} {'check_ms':>9} {'identify_ms':>12} {'wall_ms_per_s':>14} "
          f"{'cpu_ms_per_s':>13}  answer")
    for dur in (1.0, 3.0, 10.0):
        x = long_x[: int(dur * fs)]
        plan = ident.spec.mfcc_plan()
        feats = clip_features(x, ident.spec, plan=plan)
        answer = ident.identify(x, fs)
        check = ident.bpf_checks.get(answer.best_match)
        m = _median_ms(lambda: clip_features(x, ident.spec, plan=plan), repeats)
        o = _median_ms(lambda: ident.run_features(feats), repeats)
        b = _median_ms(lambda: check.measure(x, fs), repeats) if check is not None else float("nan")
        a = _median_ms(lambda: ident.identify(x, fs), repeats)
        c = _median_ms(lambda: ident.identify(x, fs), repeats, clock=time.thread_time)
        print(f"{dur:7.1f} {len(feats):8d} {m:9.3f} {o:9.3f} {b:9.3f} {a:12.3f} {a / dur:14.3f} {c / dur:13.3f}  {answer.name}")
    print("target: <= 2 ms per second of audio (issue 6)")


def bench_accuracy(ident: Identifier, *, renders: int, absent: list[str], clip_s: float, seed: int) -> None:
    from aim_mav.config import load_drone
    from aim_mav.identify import evaluate as tool
    from aim_mav.identify import simdata
    from aim_mav.identify.dataset import BACKGROUND

    known = [c for c in ident.classes if c != BACKGROUND]
    seeds = range(90000 + seed * 1000, 90000 + seed * 1000 + renders)   # never used by the training tool
    t0 = time.perf_counter()
    clips = simdata.sim_clips([load_drone(n) for n in known], seeds, duration_s=clip_s, spec=ident.spec, tag="bench")
    res = tool.identify_clips(ident, clips)
    print(f"\naccuracy on {len(clips)} held-out renders ({clip_s:g} s, seeds {seeds.start}..{seeds.stop - 1}), "
          f"{time.perf_counter() - t0:.0f} s")
    acc = tool.clip_report(res, ident.classes, title="known profiles")
    print(f"known profiles identified correctly: {100 * acc:.1f} % (target >= 95 %)")
    if absent:
        absent_profiles = [load_drone(n) for n in absent]
        ab = simdata.sim_clips(absent_profiles, seeds, duration_s=clip_s, spec=ident.spec, tag="bench")
        ra = tool.identify_clips(ident, ab)
        for n in (p.name for p in absent_profiles):
            r = [x for x in ra if x.label == n]
            share = float(np.mean([x.name == "unknown" for x in r]))
            wrong = sorted({x.name for x in r if x.name != "unknown"})
            print(f"absent profile {n}: {100 * share:.1f} % 'unknown' of {len(r)} (target >= 90 %); otherwise called {wrong}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", type=Path, default=None, help="model .onnx (default: shipped)")
    ap.add_argument("--repeats", type=int, default=50)
    ap.add_argument("--accuracy", action="store_true", help="also measure accuracy on held-out simulator renders")
    ap.add_argument("--renders", type=int, default=10, help="renders per profile for --accuracy")
    ap.add_argument("--absent", default="",
                    help="comma-separated profiles (names or YAML paths) the model was NOT trained on; "
                         "'default' = the three of tests/identify/absent_drones")
    ap.add_argument("--clip-s", type=float, default=3.0)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    ident = Identifier.load(args.model, threads=1)
    bench_speed(ident, repeats=args.repeats)
    if args.accuracy:
        absent = [n for n in args.absent.split(",") if n]
        if absent == ["default"]:
            absent = sorted(str(p) for p in (Path(__file__).resolve().parents[1] / "tests" / "identify" / "absent_drones").glob("*.yaml"))
        bench_accuracy(ident, renders=args.renders, absent=absent,
                       clip_s=args.clip_s, seed=args.seed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
