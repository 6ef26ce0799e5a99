"""``aim-mav mock-autopilot --listen CONN --flavor ardupilot|px4 [--report FILE.json] [--duration-s S]``.

A MAVLink endpoint that heartbeats like the real autopilot, answers timesync, origin and
parameter requests, and judges every external-navigation message by that autopilot's
acceptance rules (see :mod:`aim_mav.mavlink.acceptance`). Prints (and writes) the report.
"""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_arguments", "run"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--listen", metavar="CONN", default="udpin:127.0.0.1:14560",
                   help="where to listen (default udpin:127.0.0.1:14560; tcpin:127.0.0.1:5760 for TCP)")
    p.add_argument("--flavor", choices=["ardupilot", "px4"], default="ardupilot")
    p.add_argument("--report", metavar="FILE.json", help="write the report as JSON")
    p.add_argument("--duration-s", type=float, default=None, help="stop after this long (default: until Ctrl-C)")
    p.add_argument("--params", metavar="FILE", help="serve these parameters (.parm/.params) instead of factory defaults")
    p.add_argument("--no-require-origin", action="store_true", help="accept positions before SET_GPS_GLOBAL_ORIGIN")
    p.add_argument("--signing-key", metavar="FILE", help="MAVLink 2 signing key (32 bytes or 64 hex chars)")
    p.add_argument("--tlog", metavar="FILE", help="log both directions")


def run(args: argparse.Namespace) -> int:
    from aim_mav.mavlink.bridge import load_signing_key
    from aim_mav.mavlink.mock import MockAutopilot
    from aim_mav.mavlink.params import DEFAULT_PARAMS, read_param_file

    params = None
    if args.params:
        params = dict(DEFAULT_PARAMS[args.flavor])
        params.update(read_param_file(args.params))
    key = load_signing_key(args.signing_key) if args.signing_key else None
    ap = MockAutopilot(args.listen, flavor=args.flavor, params=params, require_origin=not args.no_require_origin,
                       signing_key=key, tlog=args.tlog, keep_positions=False)
    print(f"mock {args.flavor} autopilot listening on {args.listen} (bridge: --mavlink {ap.connect_url})", flush=True)
    try:
        report = ap.run_for(args.duration_s)
    except KeyboardInterrupt:
        report = ap.report()
    print(f"accepted {report.n_accepted}, rejected {report.n_rejected}")
    for reason, n in sorted(report.rejected.items(), key=lambda kv: -kv[1]):
        print(f"  {n:6d}  {reason}")
    if args.report:
        Path(args.report).write_text(report.to_json() + "\n", encoding="utf-8")
    return 0
