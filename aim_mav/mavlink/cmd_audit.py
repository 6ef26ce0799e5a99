"""``aim-mav audit --mavlink CONN --flavor ardupilot|px4``: which parameters block external nav.

Reads every parameter of the autopilot (PARAM_REQUEST_LIST) and prints, blockers first,
each parameter that matters, its value, what to set and why; exit status 1 if any blocker.
``--params FILE`` audits a ``.parm``/``.params`` file instead of a live autopilot.
"""

from __future__ import annotations

import argparse
import json

from aim_mav.errors import ConfigError

__all__ = ["add_arguments", "run"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--mavlink", metavar="CONN", help="connection string, e.g. tcp:127.0.0.1:5760 or udpin:0.0.0.0:14550")
    src.add_argument("--params", metavar="FILE", help="audit a parameter file instead of a live autopilot")
    p.add_argument("--flavor", choices=["ardupilot", "px4"], help="autopilot firmware (default: from its HEARTBEAT)")
    p.add_argument("--mode", choices=["ext_nav", "gps_input"], default="ext_nav",
                   help="what aim-mav will send: external navigation (default) or GPS_INPUT")
    p.add_argument("--latency-ms", type=float, default=100.0, help="our estimate latency budget (default 100)")
    p.add_argument("--timeout-s", type=float, default=10.0, help="give up on the link after this long (default 10)")
    p.add_argument("--json", action="store_true", help="print the findings as JSON")


def run(args: argparse.Namespace) -> int:
    from aim_mav.mavlink.params import audit, format_findings, read_param_file

    if args.params:
        if args.flavor is None:
            raise ConfigError("--params needs --flavor ardupilot|px4")
        params, flavor = read_param_file(args.params), args.flavor
    else:
        from aim_mav.mavlink._dialect import mavlink
        from aim_mav.mavlink.fetch import fetch_params

        params, ap = fetch_params(args.mavlink, timeout_s=args.timeout_s)
        m = mavlink()
        heard = {m.MAV_AUTOPILOT_ARDUPILOTMEGA: "ardupilot", m.MAV_AUTOPILOT_PX4: "px4"}.get(ap)
        flavor = args.flavor or heard
        if flavor is None:
            raise ConfigError(f"autopilot type {ap} is neither ArduPilot nor PX4; pass --flavor")
    findings = audit(params, flavor, mode=args.mode, latency_ms=args.latency_ms)
    if args.json:
        print(json.dumps([f.__dict__ for f in findings], indent=2))
    else:
        n_block = sum(f.severity == "blocker" for f in findings)
        print(f"{flavor}: {len(params)} parameters read; {n_block} blocker(s) for external navigation")
        print(format_findings(findings))
    return 1 if any(f.severity == "blocker" for f in findings) else 0
