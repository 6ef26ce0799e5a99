"""``aim-mav identify AUDIO.wav [--channel N] [--json]``: the drone type and a confidence."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("audio", type=Path, metavar="AUDIO.wav", help="recording of the drone (any rate; resampled)")
    parser.add_argument("--channel", type=int, default=0, metavar="N", help="WAV channel to use (default 0)")
    parser.add_argument("--json", action="store_true", help="print the full answer as JSON")
    parser.add_argument("--model", type=Path, default=None, metavar="MODEL.onnx",
                        help="identifier model (its .json beside it); default: the shipped model")


def run(args: argparse.Namespace) -> int:
    from aim_mav.audio.recording import read_wav
    from aim_mav.errors import AudioFormatError
    from aim_mav.identify.identifier import Identifier

    ident = Identifier.load(args.model)
    fs, x = read_wav(args.audio)
    if not 0 <= args.channel < x.shape[0]:
        raise AudioFormatError(f"{args.audio.name} has {x.shape[0]} channel(s); --channel {args.channel} is not one of 0..{x.shape[0] - 1}")
    try:
        result = ident.identify(x[args.channel], fs)
    except AudioFormatError as err:
        raise AudioFormatError(f"{args.audio.name}: {err}") from err
    if args.json:
        d = result.to_dict()
        d["file"] = str(args.audio)
        d["channel"] = args.channel
        d["model"] = str(ident.path)
        print(json.dumps(d, indent=1))
    else:
        extra = f" (closest: {result.best_match})" if not result.is_known else ""
        print(f"{result.name} {result.confidence:.3f}{extra}")
    return 0
