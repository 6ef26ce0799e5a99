"""``aim-mav simulate SCENARIO.yaml -o OUT_DIR [--seed N]``: render a scenario to a recording."""

from __future__ import annotations

import argparse
import time


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="scenario YAML (a path, or a name under params/scenarios)")
    parser.add_argument("-o", "--out", required=True, metavar="OUT_DIR", help="folder for manifest.yaml, WAVs, truth.csv")
    parser.add_argument("--seed", type=int, default=0, help="random seed (same seed, same recording)")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")


def run(args: argparse.Namespace) -> int:
    from aim_mav.progress import Percent
    from aim_mav.sim.render import render
    from aim_mav.sim.scenario import load_scenario

    scn = load_scenario(args.scenario)
    t0 = time.monotonic()
    progress = Percent(f"rendering {scn.name}", quiet=args.quiet)
    path = render(scn, args.out, seed=args.seed, progress=progress)
    progress.done()
    wall = time.monotonic() - t0
    n_mics = sum(a.geometry.n_mics for a in scn.site.arrays)
    dur = scn.duration_s
    from aim_mav.sim.flight import plan_duration_s

    dur = dur if dur is not None else plan_duration_s(list(scn.plan), scn.flight)
    print(f"wrote {path}: {dur:.1f} s, {len(scn.site.arrays)} array(s), {n_mics} mics, drone {scn.drone.name} "
          f"({wall:.1f} s wall)")
    return 0
