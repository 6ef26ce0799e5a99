"""``aim-mav replay MANIFEST.yaml --mavlink CONN [--flavor ardupilot|px4] [--tlog FILE] [--realtime]``.

Tracks a recording and streams the track over MAVLink through
:class:`aim_mav.mavlink.Bridge`: external navigation to the autopilot, ADSB_VEHICLE to
ground stations (``--gcs``), a tlog of both directions.

:func:`estimates_for_recording` turns a recording into estimates with the same front end
and tracker as ``aim-mav track``. ``--track TRACK.csv`` streams an existing track CSV
(what ``aim-mav track`` writes) instead.

Without ``--realtime`` the bridge runs on a simulated clock driven by the estimates' times:
the whole recording goes out as fast as it encodes, with the timestamps and spacing it would
have live (for the mock autopilot, tlogs, tests). With ``--realtime`` it streams at recording
pace on the monotonic clock, as for a real autopilot or SITL.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from aim_mav.records import Estimate

__all__ = ["add_arguments", "run", "estimates_for_recording", "estimates_from_track"]

log = logging.getLogger(__name__)


def estimates_for_recording(
    manifest_path: str | Path, *, mode: str = "aim", drone: str | None = None,
) -> Iterator[Estimate]:
    """The tracker's estimates for a recording, one per update, as the windows are processed.

    Front end and tracker as ``aim-mav track`` runs them (:func:`aim_mav.runtime.pipeline.iter_track`);
    the drone profile comes from ``drone``, the manifest, or identification.
    """
    from aim_mav.audio import open_recording
    from aim_mav.runtime.pipeline import iter_track, resolve_drone

    rec = open_recording(manifest_path)
    profile, _ = resolve_drone(rec, override=drone)
    yield from iter_track(rec, profile, mode=mode)  # type: ignore[arg-type]


def estimates_from_track(track_csv: str | Path, *, velocity_sigma_m_s: float = 0.3) -> Iterator[Estimate]:
    """Estimates from a track CSV (aim_mav.formats): covariance diag(sigma^2) (velocity sigma assumed)."""
    from aim_mav.formats import read_track
    from aim_mav.records import Estimate

    tr = read_track(track_csv)
    for i in range(len(tr.t_s)):
        s = tr.sigma_m[i]
        cov = np.diag([s[0] ** 2, s[1] ** 2, s[2] ** 2] + [velocity_sigma_m_s**2] * 3)
        yield Estimate(
            t_s=float(tr.t_s[i]), position_m=tuple(float(x) for x in tr.position_m[i]),
            velocity_m_s=tuple(float(x) for x in tr.velocity_m_s[i]), covariance=cov,
            motion=tr.motion[i], los=bool(tr.los[i]), quality=float(tr.quality[i]),  # type: ignore[arg-type]
        )


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("manifest", metavar="MANIFEST.yaml", help="the recording (its origin, if any, is used)")
    p.add_argument("--mavlink", metavar="CONN", action="append", required=True,
                   help="autopilot link (repeatable), e.g. tcp:127.0.0.1:5760, udpout:127.0.0.1:14560")
    p.add_argument("--gcs", metavar="CONN", action="append", default=[],
                   help="ground-station link for ADSB markers (repeatable), e.g. udpout:127.0.0.1:14550")
    p.add_argument("--flavor", choices=["ardupilot", "px4"], default="ardupilot")
    p.add_argument("--messages", default=None,
                   help="comma list of vision_position,vision_speed,odometry,gps_input (default: per flavor)")
    p.add_argument("--tlog", metavar="FILE", help="write a tlog of both directions")
    p.add_argument("--realtime", action="store_true", help="stream at recording pace (for a real autopilot or SITL)")
    p.add_argument("--track", metavar="TRACK.csv", help="stream this track CSV instead of tracking the recording")
    p.add_argument("--origin", metavar="LAT,LON,ALT", help="geodetic origin when the manifest has none")
    p.add_argument("--signing-key", metavar="FILE", help="MAVLink 2 signing key (32 bytes or 64 hex characters)")
    p.add_argument("--rate-hz", type=float, default=45.0, help="maximum external-nav rate, 20..50 Hz (default 45)")
    p.add_argument("--wait-s", type=float, default=10.0, help="how long to wait for the autopilot (default 10 s)")
    p.add_argument("--mode", choices=["aim", "paper"], default="aim", help="tracker mode (as in aim-mav track)")
    p.add_argument("--drone", default=None, help="drone profile (overrides the manifest)")


def _origin(args: argparse.Namespace, manifest_origin):
    from aim_mav.config import GeodeticOrigin
    from aim_mav.errors import ConfigError

    if args.origin:
        try:
            lat, lon, alt = (float(x) for x in args.origin.split(","))
        except ValueError as err:
            raise ConfigError(f"--origin {args.origin!r}: expected LAT,LON,ALT in degrees and metres") from err
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise ConfigError(f"--origin {args.origin!r}: latitude must be in -90..90 and longitude in -180..180")
        return GeodeticOrigin(lat, lon, alt)
    return manifest_origin


def run(args: argparse.Namespace) -> int:
    from aim_mav.config import load_manifest
    from aim_mav.errors import LinkError
    from aim_mav.mavlink.bridge import Bridge, OutputSpec, load_signing_key
    from aim_mav.mavlink.clock import MonotonicClock, SimulatedClock
    from aim_mav.mavlink.stream import stream_estimates

    manifest = load_manifest(args.manifest)
    origin = _origin(args, manifest.origin)
    if origin is None:
        log.warning("replay: no geodetic origin (manifest 'origin' or --origin): no SET_GPS_GLOBAL_ORIGIN, no ADSB "
                    "markers; an autopilot EKF then has no global position")
    estimates = estimates_from_track(args.track) if args.track else estimates_for_recording(args.manifest, mode=args.mode, drone=args.drone)
    messages = tuple(m.strip() for m in args.messages.split(",")) if args.messages else None
    outputs = [OutputSpec(u, role="autopilot") for u in args.mavlink] + [OutputSpec(u, role="gcs") for u in args.gcs]
    key = load_signing_key(args.signing_key) if args.signing_key else None
    clock = MonotonicClock() if args.realtime else SimulatedClock()
    with Bridge(outputs, flavor=args.flavor, origin=origin, messages=messages, clock=clock, signing_key=key,
                tlog=args.tlog, max_rate_hz=args.rate_hz) as bridge:
        if not bridge.wait_ready(args.wait_s):
            st = [o for o in bridge.status().outputs if o.role == "autopilot" and not (o.peer_alive and (o.origin_reported or origin is None))]
            raise LinkError(f"{', '.join(o.url for o in st)}: no autopilot {'heartbeat' if not st or not st[0].peer_alive else 'origin acknowledgement'} "
                            f"within {args.wait_s:.0f} s")
        summary = stream_estimates(bridge, estimates, realtime=args.realtime)
        status = bridge.status()
    print(f"replay: {summary.n_sent} of {summary.n_estimates} estimates sent over {summary.duration_s:.1f} s "
          f"of recording in {summary.wall_s:.1f} s; dropped {summary.dropped or 'none'}")
    print("sent: " + ", ".join(f"{k} {v}" for k, v in sorted(status.sent.items())))
    for e in status.events:
        print(f"  {e}")
    if args.tlog:
        print(f"tlog: {args.tlog}", file=sys.stderr)
    return 0
