#!/usr/bin/env python3
"""Simulator speed: seconds of audio rendered per second of wall time, on one core.

A 60 s flight (climb, square, yaw, descent) of a DJI Mini 2 in a box room with
first-order reflections off all six surfaces, one 6-mic array at 48 kHz, diffuse ambient
and self-noise. Target (issue 2): >= 4x real time on ONE core. Run as

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python tools/bench_sim.py [--repeat 3] [--profile]

The thread variables are also set here before numpy is imported. Prints a table with the
median over the repeats of wall time and of process CPU time (the machine is shared: when
other jobs load it, wall time measures them too; CPU time is what one core spends).
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import yaml  # noqa: E402

SCENARIO = """
name: bench_60s
site:
  name: bench_room
  room: {min_m: [0, 0, 0], max_m: [12, 10, 4], reflection: {walls: 0.6, floor: 0.7, ceiling: 0.5}}
  arrays:
    - {id: a1, geometry: respeaker_6mic, position_m: [1.0, 1.0, 0.05]}
drone: dji_mini2
start_m: [3.0, 3.0, 0.0]
duration_s: 60.0
plan:
  - hover: {duration_s: 3}
  - vertical: {dz_m: 1.5, speed_m_s: 0.5}
  - waypoints: {points_m: [[9, 3, 1.5], [9, 8, 1.5], [3, 8, 1.5], [3, 3, 1.5]], speed_m_s: 1.0, pause_s: 2}
  - yaw: {angle_deg: 180, rate_deg_s: 45}
  - move: {by_m: [3, 2, 1], speed_m_s: 1.0, yaw_deg: 90}
  - vertical: {dz_m: -1.0, speed_m_s: 0.5}
  - hover: {duration_s: 20}
noise: {ambient_db: 35, mic_self_noise_db: 35}
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--profile", action="store_true", help="print a cProfile of one render instead")
    ap.add_argument("--more", action="store_true",
                    help="also time the same flight with two shelves, and with 3 arrays (cost of obstacles, arrays)")
    args = ap.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from aim_mav.config import Node
    from aim_mav.sim.render import render_audio
    from aim_mav.sim.scenario import scenario_from_node

    scn = scenario_from_node(Node(yaml.safe_load(SCENARIO), source="bench_sim.py"), relative_to=Path.cwd())
    paths = 1 + sum(1 for v in scn.site.room.reflection.values() if v > 0)
    if args.profile:
        import cProfile
        import pstats

        cProfile.runctx("render_audio(scn, seed=0)", globals(), locals(), "/tmp/bench_sim.prof")
        pstats.Stats("/tmp/bench_sim.prof").sort_stats("cumulative").print_stats(25)
        return 0
    variants = [("bench_60s", scn)]
    if args.more:
        import dataclasses

        from aim_mav.config import Box

        shelves = (Box("s1", (5.0, 4.5, 0.0), (8.0, 5.0, 2.2)), Box("s2", (2.0, 1.6, 0.0), (3.0, 2.0, 2.2)))
        site_obs = dataclasses.replace(scn.site, obstacles=shelves)
        a0 = scn.site.arrays[0]
        more = tuple(dataclasses.replace(a0, id=f"a{k}", position_m=p) for k, p in ((2, (11.0, 1.0, 0.05)), (3, (6.0, 9.0, 0.05))))
        site_3 = dataclasses.replace(scn.site, arrays=(a0,) + more)
        variants += [("+2 shelves", dataclasses.replace(scn, site=site_obs)), ("3 arrays", dataclasses.replace(scn, site=site_3))]
    print(f"{'scenario':<12} {'audio_s':>8} {'channels':>8} {'paths':>5} {'rate_hz':>7} {'wall_s(med)':>11} "
          f"{'audio_s/wall_s':>14} {'cpu_s(med)':>10} {'audio_s/cpu_s':>13} {'target':>6}")
    for name, sc in variants:
        walls, cpus = [], []
        for i in range(args.repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            res = render_audio(sc, seed=i)
            walls.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
        dur = res.duration_s
        n_ch = sum(a.shape[0] for a in res.audio.values())
        med, med_cpu = statistics.median(walls), statistics.median(cpus)
        target = ">= 4" if name == "bench_60s" else ""
        print(f"{name:<12} {dur:8.1f} {n_ch:8d} {paths:5d} {res.sample_rate_hz:7d} {med:11.2f} {dur / med:14.2f} "
              f"{med_cpu:10.2f} {dur / med_cpu:13.2f} {target:>6}")
        print(f"  runs: wall {', '.join(f'{w:.2f}' for w in walls)} s; cpu {', '.join(f'{w:.2f}' for w in cpus)} s")
    print(f"threads: OMP={os.environ['OMP_NUM_THREADS']} OPENBLAS={os.environ['OPENBLAS_NUM_THREADS']}; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print("cpu_s is the process's CPU time: on a shared machine it is what one dedicated core would take.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
