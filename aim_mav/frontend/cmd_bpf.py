"""``aim-mav bpf AUDIO.wav [--channel N] [--drone PROFILE] -o bpf.csv``.

One row per window: ``t_s,bpf_hz,n_peaks,peaks_hz`` (peaks_hz: one fundamental per BPF
family, lowest first, joined with ``;``; ``nan``/0/empty when no drone tone is found).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from aim_mav.errors import AudioFormatError

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("audio", type=Path, help="a WAV file (any channel count)")
    parser.add_argument("--channel", type=int, default=0, help="WAV channel to analyse (default 0)")
    parser.add_argument("--drone", default=None, help="drone profile (name under params/drones or a path): bounds the BPF search")
    parser.add_argument("-o", "--output", default="-", help="output CSV (default: standard output)")
    parser.add_argument("--window-s", type=float, default=0.05, help="window length (s), default 0.05")
    parser.add_argument("--hop-s", type=float, default=0.05, help="hop (s), default 0.05")
    parser.add_argument("--bpf-window-s", type=float, default=None, help="frequency window (s) for the BPF, default = window")


def _fmt(v: float) -> str:
    return "nan" if not math.isfinite(v) else f"{v:.3f}"


def run(args: argparse.Namespace) -> int:
    from aim_mav.audio import read_wav
    from aim_mav.config import load_drone
    from aim_mav.frontend.bpf import BpfAnalyzer, BpfConfig
    from aim_mav.frontend.frames import iter_frames

    fs, x = read_wav(args.audio)
    if not 0 <= args.channel < x.shape[0]:
        raise AudioFormatError(f"{args.audio.name} has {x.shape[0]} channel(s); --channel {args.channel} is not one of 0..{x.shape[0] - 1}")
    drone = load_drone(args.drone, source="--drone") if args.drone else None
    cfg = BpfConfig(window_s=args.bpf_window_s or args.window_s)
    an = BpfAnalyzer(fs, search_hz=drone.bpf_range_hz if drone else None, n_blades=drone.n_blades if drone else None, config=cfg)
    out = sys.stdout if args.output == "-" else open(args.output, "w", encoding="utf-8", newline="")
    try:
        out.write("t_s,bpf_hz,n_peaks,peaks_hz\n")
        mono = x[args.channel]
        for t_s, fr in iter_frames(mono, fs, window_s=args.window_s, hop_s=args.hop_s):
            est = an.update(fr[0])
            peaks = ";".join(f"{p:.3f}" for p in est.peaks_hz)
            out.write(f"{t_s:.4f},{_fmt(est.bpf_hz)},{est.n_peaks},{peaks}\n")
    finally:
        if out is not sys.stdout:
            out.close()
    return 0
