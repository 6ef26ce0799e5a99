"""``aim-mav track MANIFEST.yaml -o track.csv [--mode paper|aim] [--plot track.png]``.

Writes the track CSV of DESIGN.md (one row per update, >= 20 Hz, no gaps: the tracker
coasts with a growing sigma through NLoS), prints what the tracker could not do, and,
when ``truth.csv`` sits beside the manifest, the error against it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("manifest", help="recording manifest (manifest.yaml)")
    parser.add_argument("-o", "--out", required=True, metavar="TRACK_CSV", help="track CSV to write")
    parser.add_argument("--mode", choices=["aim", "paper"], default="aim",
                        help="aim: the default filter; paper: Algorithm 1 of the paper")
    parser.add_argument("--drone", default=None, help="drone profile (overrides the manifest; default: manifest or identify)")
    parser.add_argument("--no-aids", action="store_true", help="ignore the manifest's take-off point and route")
    parser.add_argument("--plot", default=None, metavar="PNG", help="top view and height over time (with truth if present)")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")


def plot_track(path: str | Path, estimates, truth=None, *, title: str = "") -> None:
    """Top view and height over time; truth dashed when given."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.array([e.t_s for e in estimates])
    p = np.array([e.position_m for e in estimates]).reshape(-1, 3)
    s = np.array([e.sigma_m for e in estimates]).reshape(-1, 3)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5), gridspec_kw={"width_ratios": [1, 1.4]})
    if truth is not None:
        ax1.plot(truth.position_m[:, 0], truth.position_m[:, 1], "k--", lw=1, label="truth")
        ax2.plot(truth.t_s, truth.position_m[:, 2], "k--", lw=1, label="truth")
    ax1.plot(p[:, 0], p[:, 1], "-", color="tab:blue", lw=1.2, label="track")
    ax1.set_xlabel("east x (m)")
    ax1.set_ylabel("north y (m)")
    ax1.set_aspect("equal", adjustable="datalim")
    ax1.legend(loc="best")
    ax1.set_title("top view")
    ax2.plot(t, p[:, 2], color="tab:blue", lw=1.2, label="track z")
    ax2.fill_between(t, p[:, 2] - s[:, 2], p[:, 2] + s[:, 2], color="tab:blue", alpha=0.2, label="±1 σ")
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("height z (m)")
    ax2.legend(loc="best")
    ax2.set_title("height")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run(args: argparse.Namespace) -> int:
    from aim_mav.audio import open_recording
    from aim_mav.eval.metrics import error_stats
    from aim_mav.formats import read_truth, write_track
    from aim_mav.progress import Percent
    from aim_mav.runtime.pipeline import track_recording, truth_errors_m

    rec = open_recording(args.manifest)
    progress = Percent("tracking", quiet=args.quiet)
    result = track_recording(rec, mode=args.mode, drone=args.drone, use_aids=not args.no_aids, progress=progress)
    progress.done()
    n = write_track(args.out, result.estimates)
    rate = n / result.duration_s if result.duration_s > 0 else 0.0
    print(f"wrote {args.out}: {n} estimates ({rate:.1f} Hz) over {result.duration_s:.1f} s; "
          f"drone {result.drone.name} ({result.drone_source})")
    print(result.summary_text)
    truth = read_truth(rec.manifest.truth_csv) if rec.manifest.truth_csv is not None else None
    if truth is not None and result.estimates:
        print(f"error against truth.csv: mean 3-D {error_stats(truth_errors_m(result, truth)).row()}")
    if args.plot:
        if not result.estimates:
            print(f"no estimates: {args.plot} not written", file=sys.stderr)
        else:
            plot_track(args.plot, result.estimates, truth, title=f"{Path(args.manifest).parent.name} ({args.mode})")
            print(f"wrote {args.plot}")
    if not result.estimates:
        print("no estimate could be made (see above)", file=sys.stderr)
        return 1
    return 0
