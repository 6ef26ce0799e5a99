#!/usr/bin/env python3
"""Soak the whole live pipeline (`aim-mav run`): a looped simulated flight for N minutes.

The default scenario is rendered once, played in a loop on fake ALSA arrays at real-time
pace (aim_mav.audio.alsa_fake), captured through PortAudio, tracked and streamed to an
in-process mock ArduPilot by :class:`aim_mav.runtime.live.LiveRunner`, exactly as
`aim-mav run` does. Prints, every ``--report-s`` and at the end: windows processed, windows
expected from the wall time, capture gaps, estimates sent and accepted, RSS and its growth
since the first report, latency (median, p90) and processing headroom. Exit status 1 if a
window was dropped, a message rejected, or RSS grew by 5 % or more (issue 7's criteria).

    python tools/soak_run.py --minutes 30
"""

from __future__ import annotations

import argparse
import contextlib
import json
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np


def rss_mb() -> float:
    with open("/proc/self/status", encoding="ascii") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


@contextlib.contextmanager
def mock_process(report_path: Path, *, require_origin: bool):
    """``aim-mav mock-autopilot`` (ArduPilot) in a child process; yields the bridge's URL.
    On exit it is interrupted, which makes it write its JSON report to ``report_path``."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    cmd = [sys.executable, "-m", "aim_mav.cli", "mock-autopilot", "--listen", f"udpin:127.0.0.1:{port}",
           "--flavor", "ardupilot", "--report", str(report_path)]
    if not require_origin:
        cmd.append("--no-require-origin")
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        proc.stdout.readline()  # "mock ardupilot autopilot listening on ..."
        yield f"udpout:127.0.0.1:{port}"
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--report-s", type=float, default=60.0)
    ap.add_argument("--scenario", default="default")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--speed", type=float, default=1.0,
                    help="play the recording at this multiple of real time: at 10, keeping up with no dropped "
                         "window shows a processing headroom of 10x through the real capture path (default 1)")
    args = ap.parse_args(argv)

    from aim_mav.audio.alsa_fake import replay_manifest_live
    from aim_mav.config import load_manifest
    from aim_mav.mavlink import OutputSpec
    from aim_mav.runtime.live import LiveRunner
    from aim_mav.sim import load_scenario, render

    tmp = Path(tempfile.mkdtemp(prefix="aim-soak-"))
    manifest = render(load_scenario(args.scenario), tmp / "rec", seed=args.seed)
    drone = load_manifest(manifest).drone
    duration_s = args.minutes * 60.0 * args.speed  # of audio
    # the feeder (the fake device's side) is a child process too: at --speed 10 its loop would
    # otherwise take a share of our GIL that a real array never does
    with replay_manifest_live(manifest, tmp / "alsa", speed=args.speed, loop=True, feeders_in_process=True) as replay:
        # the autopilot is another process, as in the field: in this one it would share our GIL
        with mock_process(tmp / "mock.json", require_origin=replay.site.origin is not None) as url:
            runner = LiveRunner(replay.site, outputs=[OutputSpec(url, role="autopilot")], drone=drone,
                                units=replay.units, scale=replay.units_per_full_scale)
            rows: list[tuple[float, float]] = []
            done = threading.Event()

            def report() -> None:
                t0 = time.monotonic()
                while not done.wait(args.report_s):
                    st = runner.stats
                    rss = rss_mb()
                    rows.append((time.monotonic() - t0, rss))
                    lat = np.asarray(list(st.latencies_s)[-2000:]) * 1e3
                    print(f"{time.monotonic() - t0:7.0f} s  windows {st.windows:7d}  sent {st.sent:7d}  "
                          f"gaps {dict(st.gaps) or 0}  RSS {rss:7.1f} MB  latency median "
                          f"{np.median(lat) if lat.size else float('nan'):.2f} ms", flush=True)

            threading.Thread(target=report, daemon=True).start()
            replay.start()
            t_start = time.monotonic()
            stats = runner.run(duration_s=duration_s)
            wall = time.monotonic() - t_start
            done.set()
    rep = json.loads((tmp / "mock.json").read_text(encoding="utf-8"))
    expected = int(wall * args.speed / 0.05)
    growth = 100.0 * (rows[-1][1] - rows[0][1]) / rows[0][1] if len(rows) >= 2 else float("nan")
    lat = np.asarray(stats.latencies_s) * 1e3
    print(f"\nsoak: {wall / 60:.1f} min wall at {args.speed:g}x real time, {stats.windows} windows processed of "
          f"~{expected} expected, "
          f"gaps {stats.gaps or 'none'}")
    print(f"  estimates {stats.estimates}, sent {stats.sent} (not sent: {stats.not_sent or 'none'}); mock accepted "
          f"{rep['n_accepted']}, rejected {rep['n_rejected']} {rep['rejected'] or ''}")
    print(f"  RSS growth since the first report: {growth:+.2f} % (limit 5 %)")
    if lat.size:
        print(f"  latency median {np.median(lat):.2f} ms, p90 {np.percentile(lat, 90):.2f} ms; "
              f"headroom {stats.headroom:.1f}x real time")
        wall_ms, cpu_ms = np.median(stats.processing_s) * 1e3, np.median(stats.processing_cpu_s) * 1e3
        print(f"  per window (front end + tracker + bridge, median): {wall_ms:.2f} ms wall, {cpu_ms:.2f} ms CPU "
              f"(headroom {stats.cpu_headroom:.1f}x per CPU second); whole process {stats.process_cpu_s:.1f} CPU s "
              f"over {stats.wall_s:.1f} s wall ({stats.audio_s / max(stats.process_cpu_s, 1e-9):.1f}x real time "
              "per CPU second, capture and bridge threads included)")
    dropped = stats.windows < expected - 5 * args.speed or bool(set(stats.gaps) - {"closed"})
    ok = not dropped and rep["n_rejected"] == 0 and rep["n_accepted"] > 0 and (growth < 5.0 if np.isfinite(growth) else True)
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
