"""``aim-mav evaluate [--suite paper|smoke] -o REPORT_DIR``: the paper's experiments, one table."""

from __future__ import annotations

import argparse
import os
import sys


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--suite", choices=["paper", "smoke"], default="paper",
                        help="paper: every experiment of params/scenarios/paper; smoke: the demo scenario only")
    parser.add_argument("-o", "--out", required=True, metavar="REPORT_DIR", help="folder for report.md, cdf.png, recordings/")
    parser.add_argument("--seed", type=int, default=None, help="render seed (default: the reporting seed)")
    parser.add_argument("--offset", type=float, nargs=3, default=None, metavar=("DX", "DY", "DZ"),
                        help="shift every trajectory by this many metres (default: the reporting shift)")
    parser.add_argument("--only", default=None, help="run only experiments whose scenario contains this text")
    parser.add_argument("--workers", type=int, default=max(1, min(2, os.cpu_count() or 1)),
                        help="parallel processes (default: up to 2)")


def run(args: argparse.Namespace) -> int:
    from aim_mav.errors import AimError
    from aim_mav.eval.report import report_table, write_report
    from aim_mav.eval.suite import PAPER_SUITE, REPORT_OFFSET_M, REPORT_SEED, SMOKE_SUITE, progress_stderr, run_suite

    suite = PAPER_SUITE if args.suite == "paper" else SMOKE_SUITE
    if args.only:
        suite = tuple(e for e in suite if args.only in e.scenario)
        if not suite:
            raise AimError(f"--only {args.only!r} matches no experiment of the {args.suite} suite")
    seed = REPORT_SEED if args.seed is None else args.seed
    offset = REPORT_OFFSET_M if args.offset is None else tuple(args.offset)
    results = run_suite(suite, args.out, seed=seed, offset_m=offset, workers=args.workers, progress=progress_stderr)
    path = write_report(results, args.out, seed=seed, offset_m=offset)
    print(report_table(results))
    print(f"wrote {path}", file=sys.stderr)
    return 0
