"""``aim-mav run --site SITE.yaml --mavlink CONN [--tlog FILE] [--stats]``: the live job.

Live capture from the site's arrays -> front end -> tracker -> MAVLink, until Ctrl-C or
SIGTERM (both stop cleanly: streams closed, tlog flushed and closed). A status line on
stderr shows the track state, what was sent, the latency and overflow counts; ``--stats``
prints a latency histogram and the processing headroom at exit.
"""

from __future__ import annotations

import argparse
import signal
import threading


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--site", required=True, help="site file (arrays with their devices, origin); a path or a name")
    parser.add_argument("--mavlink", action="append", default=[], metavar="CONN",
                        help="autopilot link (repeatable), e.g. udpout:127.0.0.1:14560, tcp:127.0.0.1:5760, /dev/ttyACM0")
    parser.add_argument("--gcs", action="append", default=[], metavar="CONN",
                        help="ground station for ADSB markers (repeatable), e.g. udpout:127.0.0.1:14550")
    parser.add_argument("--flavor", choices=["ardupilot", "px4"], default="ardupilot")
    parser.add_argument("--drone", default=None, help="drone profile (default: the site's 'drone', else identify)")
    parser.add_argument("--mode", choices=["aim", "paper"], default="aim")
    parser.add_argument("--takeoff", default=None, metavar="X,Y,Z", help="known take-off point, site frame (m)")
    parser.add_argument("--tlog", default=None, metavar="FILE", help="tlog of both directions")
    parser.add_argument("--track-csv", default=None, metavar="FILE", help="also write the track CSV")
    parser.add_argument("--signing-key", default=None, metavar="FILE", help="MAVLink 2 signing key")
    parser.add_argument("--stats", action="store_true", help="latency histogram and headroom at exit")
    parser.add_argument("--duration-s", type=float, default=None, help="stop after this much audio")
    parser.add_argument("-q", "--quiet", action="store_true", help="no status line")


def run(args: argparse.Namespace) -> int:
    from aim_mav.config import load_drone, load_site
    from aim_mav.errors import ConfigError
    from aim_mav.formats import TrackWriter
    from aim_mav.mavlink import OutputSpec, load_signing_key
    from aim_mav.progress import StatusLine
    from aim_mav.runtime.live import LiveRunner, latency_histogram

    site = load_site(args.site)
    if not args.mavlink and not args.gcs and not args.track_csv and not args.tlog:
        raise ConfigError("nothing to send to: give --mavlink CONN (and/or --gcs, --track-csv, --tlog)")
    ref = args.drone or site.drone
    drone = load_drone(ref, source="--drone" if args.drone else site.source) if ref else None
    aids = None
    if args.takeoff:
        from aim_mav.tracking import Aids

        try:
            x, y, z = (float(v) for v in args.takeoff.split(","))
        except ValueError as err:
            raise ConfigError(f"--takeoff {args.takeoff!r}: expected X,Y,Z in metres") from err
        aids = Aids(takeoff_m=(x, y, z))
    outputs = [OutputSpec(u, role="autopilot") for u in args.mavlink] + [OutputSpec(u, role="gcs") for u in args.gcs]
    writer = TrackWriter(args.track_csv) if args.track_csv else None
    status = None if args.quiet else StatusLine()
    runner = LiveRunner(
        site, outputs=outputs, drone=drone, mode=args.mode, aids=aids, flavor=args.flavor, tlog=args.tlog,
        signing_key=load_signing_key(args.signing_key) if args.signing_key else None,
        on_estimate=writer.write if writer else None,
        status=status,
    )

    def _stop(signum, frame):  # noqa: ANN001
        runner.stop()

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, _stop)
        signal.signal(signal.SIGTERM, _stop)
    try:
        stats = runner.run(duration_s=args.duration_s)
    finally:
        if writer:
            writer.close()
    if status is not None:
        status.done()
    print(f"run: {stats.windows} windows, {stats.estimates} estimates, {stats.sent} sent over {stats.audio_s:.1f} s "
          f"of audio ({stats.wall_s:.1f} s wall); drone {stats.drone or 'not identified'}; "
          f"gaps {stats.gaps or 'none'}; not sent {stats.not_sent or 'none'}")
    if args.stats:
        for line in latency_histogram(stats.latencies_s):
            print(line)
        print(f"processing headroom (front end + tracker + bridge per window): {stats.headroom:.1f}x real time "
              f"wall clock, {stats.cpu_headroom:.1f}x per CPU second")
    return 0
