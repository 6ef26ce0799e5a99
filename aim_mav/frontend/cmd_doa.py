"""``aim-mav doa MANIFEST.yaml [--array ID] -o doa.csv``.

One row per window and array: ``t_s,array_id,azimuth_deg,elevation_deg,quality``
(azimuth counter-clockwise from the array's x-axis, elevation above the array plane;
``nan`` and quality 0 when the window gives no direction, e.g. silence).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("manifest", type=Path, help="recording manifest (YAML)")
    parser.add_argument("--array", default=None, help="only this array id (default: every array)")
    parser.add_argument("-o", "--output", default="-", help="output CSV (default: standard output)")
    parser.add_argument("--window-s", type=float, default=0.05, help="window length (s), default 0.05")
    parser.add_argument("--hop-s", type=float, default=0.05, help="hop (s), default 0.05")


def run(args: argparse.Namespace) -> int:
    from aim_mav.audio import open_recording
    from aim_mav.frontend.pipeline import observe

    rec = open_recording(args.manifest)
    ids = [args.array] if args.array else None
    out = sys.stdout if args.output == "-" else open(args.output, "w", encoding="utf-8", newline="")
    try:
        out.write("t_s,array_id,azimuth_deg,elevation_deg,quality\n")
        for t_s, obs in observe(rec, window_s=args.window_s, hop_s=args.hop_s, array_ids=ids):
            for o in obs:
                if o.doa is None:
                    out.write(f"{t_s:.4f},{o.array_id},nan,nan,0.000\n")
                    continue
                az = math.degrees(o.doa.azimuth_rad)
                el = math.degrees(o.doa.elevation_rad)
                out.write(f"{t_s:.4f},{o.array_id},{az:.3f},{el:.3f},{o.doa.quality:.3f}\n")
    finally:
        if out is not sys.stdout:
            out.close()
    return 0
