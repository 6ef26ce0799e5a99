#!/usr/bin/env python3
"""Benchmark `aim-mav track`: front end + tracker per 50 ms window, and real-time factor.

Issue 4 asks: front end plus tracker <= 3 ms per 50 ms window, and `track` >= 15x faster
than real time on one core. Renders (or reuses) a scenario, then runs the same pipeline as
`aim-mav track` with BLAS/OpenMP limited to one thread, timing each stage per window.
Prints medians over the windows of one run (the machine is shared: CPU time is printed
beside wall time, since wall time also measures other jobs).

    python tools/bench_pipeline.py                      # the 10 m square, LoS, one array
    python tools/bench_pipeline.py --scenario paper/warehouse_4arrays
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402


def host_line() -> str:
    """The CPU model and a fixed pure-Python loop's time, to read a figure against its host:
    the same code has measured 2.4 and 4.9 ms per window on two hosts here (the slower a
    first-generation EPYC at 2 GHz, where the loop of 10^6 additions takes 69-73 ms)."""
    model = "unknown CPU"
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            model = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), model)
    except OSError:
        pass
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        s = 0
        for i in range(1_000_000):
            s += i
        best = min(best, time.perf_counter() - t0)
    return f"host: {model}, {os.cpu_count()} CPU(s); a pure-Python loop of 10^6 additions: {best * 1e3:.0f} ms"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="paper/square_10m_los")
    ap.add_argument("--manifest", default=None, help="an existing recording instead of rendering --scenario")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--mode", choices=["aim", "paper"], default="aim")
    ap.add_argument("--cli", action="store_true", help="also time the `aim-mav track` command end to end")
    args = ap.parse_args(argv)

    from aim_mav.audio import open_recording
    from aim_mav.frontend import FrontEnd, iter_frames
    from aim_mav.tracking import Tracker, aids_from_manifest

    if args.manifest:
        manifest = Path(args.manifest)
    else:
        from aim_mav.sim import load_scenario, render

        manifest = render(load_scenario(args.scenario), Path(tempfile.mkdtemp()) / "rec", seed=args.seed)
    rec = open_recording(manifest)
    m = rec.manifest
    t_read = time.perf_counter()
    audio = [rec.read_array(a.id) for a in m.arrays]
    read_s = time.perf_counter() - t_read
    fronts = [FrontEnd(a.placement.geometry, sample_rate_hz=m.sample_rate_hz, speed_of_sound_m_s=m.speed_of_sound_m_s,
                       drone=m.drone, array_id=a.id, units=m.units) for a in m.arrays]
    tracker = Tracker([a.placement for a in m.arrays], m.drone, speed_of_sound_m_s=m.speed_of_sound_m_s,
                      mode=args.mode, aids=aids_from_manifest(m))
    fe_ms, tr_ms = [], []
    wall0, cpu0 = time.perf_counter(), time.process_time()
    for frames in zip(*(iter_frames(x, m.sample_rate_hz) for x in audio)):
        t0 = time.perf_counter()
        obs = [fe.process(t, fr) for fe, (t, fr) in zip(fronts, frames)]
        t1 = time.perf_counter()
        tracker.update(frames[0][0], obs)
        t2 = time.perf_counter()
        fe_ms.append((t1 - t0) * 1e3)
        tr_ms.append((t2 - t1) * 1e3)
    wall = time.perf_counter() - wall0 + read_s
    cpu = time.process_time() - cpu0 + read_s
    n_arr = len(m.arrays)
    fe, tr = np.array(fe_ms), np.array(tr_ms)
    print(host_line())
    print(f"recording {manifest} ({rec.duration_s:.1f} s, {n_arr} array(s), {len(fe)} windows, mode {args.mode})")
    print("| stage | median ms / window | p90 ms | per array |")
    print("|---|---|---|---|")
    print(f"| front end | {np.median(fe):.2f} | {np.percentile(fe, 90):.2f} | {np.median(fe) / n_arr:.2f} |")
    print(f"| tracker | {np.median(tr):.2f} | {np.percentile(tr, 90):.2f} | |")
    print(f"| front end + tracker | {np.median(fe + tr):.2f} | {np.percentile(fe + tr, 90):.2f} | (bar 3 ms for one array) |")
    print(f"real-time factor (read + front end + tracker): {rec.duration_s / wall:.1f}x wall, "
          f"{rec.duration_s / cpu:.1f}x CPU (bar 15x on one core)")
    if args.cli:
        print(_time_cli(manifest, args.mode, rec.duration_s))
    return 0


def _time_cli(manifest: Path, mode: str, duration_s: float, runs: int = 3) -> str:
    """`aim-mav track` end to end as an installed copy runs it: median of ``runs`` after one warm-up.

    pip compiles an installed package's bytecode; a shell with PYTHONDONTWRITEBYTECODE
    (as on this project's VMs) would compile every module at every start instead, so the runs
    get a bytecode cache of their own, filled by the warm-up run.
    """
    import subprocess
    import sys

    tmp = Path(tempfile.mkdtemp())
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = str(tmp / "pycache")
    cmd = [sys.executable, "-m", "aim_mav.cli", "track", str(manifest), "-o", str(tmp / "track.csv"), "--mode", mode]
    times = []
    for _ in range(runs + 1):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, env=env)
        times.append(time.perf_counter() - t0)
    cli_s = float(np.median(times[1:]))
    return (f"`aim-mav track` end to end (interpreter start, imports, read, track, CSV), median of {runs} runs: "
            f"{cli_s:.2f} s for {duration_s:.1f} s of audio, {duration_s / cli_s:.1f}x real time "
            f"(first run, compiling bytecode: {times[0]:.2f} s)")


if __name__ == "__main__":
    raise SystemExit(main())
