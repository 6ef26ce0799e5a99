"""``aim-mav demo``: the whole job on the embedded default scenario, no hardware needed.

1. renders ``params/scenarios/default.yaml`` with the acoustic flight simulator into
   ``OUT_DIR`` (default ``aim-demo/``) and summarises the recording;
2. tracks it (front end + default filter) into ``OUT_DIR/track.csv`` and ``track.png``
   and prints the error against the simulator's truth;
3. streams the track over MAVLink to an in-process mock ArduPilot (or PX4) that applies the
   autopilot's acceptance rules, writes ``OUT_DIR/demo.tlog`` and prints the verdict.
   ``--gcs udpout:127.0.0.1:14550`` also shows the drone in QGroundControl (ADSB_VEHICLE).
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import numpy as np

DEFAULT_SCENARIO = "default"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-o", "--out", default="aim-demo", metavar="OUT_DIR", help="output folder (default: aim-demo)")
    parser.add_argument("--scenario", default=DEFAULT_SCENARIO, help="scenario name or path (default: the embedded default)")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the render")
    parser.add_argument("--flavor", choices=["ardupilot", "px4"], default="ardupilot", help="mock autopilot flavour")
    parser.add_argument("--gcs", action="append", default=[], metavar="CONN",
                        help="also send ADSB_VEHICLE markers here, e.g. udpout:127.0.0.1:14550 (QGroundControl)")


def summarise_recording(manifest_path: Path) -> list[str]:
    """Lines describing a rendered recording: duration, motions flown, level per array."""
    from aim_mav.audio import open_recording
    from aim_mav.formats import read_truth

    rec = open_recording(manifest_path)
    m = rec.manifest
    lines = [f"recording {manifest_path} ({rec.duration_s:.1f} s at {m.sample_rate_hz} Hz, "
             f"drone {m.drone.name if m.drone else 'unknown'})"]
    if m.truth_csv is not None:
        truth = read_truth(m.truth_csv)
        dt = np.diff(truth.t_s, append=truth.t_s[-1])
        share = Counter()
        for motion, d in zip(truth.motion, dt):
            share[motion] += float(d)
        path_m = float(np.linalg.norm(np.diff(truth.position_m, axis=0), axis=1).sum())
        lines.append("flown: " + ", ".join(f"{k} {v:.1f} s" for k, v in share.most_common())
                     + f"; path length {path_m:.1f} m, height {truth.position_m[:, 2].min():.1f}"
                     f"-{truth.position_m[:, 2].max():.1f} m")
    for a in m.arrays:
        x = rec.read_array(a.id)
        rms = float(np.sqrt(np.mean(x**2)))
        unit = "dB SPL" if m.units == "pascal" else "dBFS"
        ref = 20e-6 if m.units == "pascal" else 1.0
        lines.append(f"array {a.id} ({a.placement.geometry.name} at {list(a.placement.position_m)}): "
                     f"{20 * np.log10(max(rms, 1e-12) / ref):.1f} {unit} mean level")
    return lines


def run(args: argparse.Namespace) -> int:
    from aim_mav.progress import Percent
    from aim_mav.sim import load_scenario, render

    out = Path(args.out)
    scenario = load_scenario(args.scenario)
    show = Percent(f"simulating {scenario.name}")
    manifest = render(scenario, out, seed=args.seed, progress=show)
    show.done()
    for line in summarise_recording(manifest):
        print(line)

    from aim_mav.eval.metrics import error_stats
    from aim_mav.formats import read_truth, write_track
    from aim_mav.mavlink import stream_to_mock
    from aim_mav.runtime.cmd_track import plot_track
    from aim_mav.runtime.pipeline import track_recording, truth_errors_m

    show = Percent("tracking")
    result = track_recording(manifest, progress=show)
    show.done()
    write_track(out / "track.csv", result.estimates)
    truth = read_truth(out / "truth.csv")
    plot_track(out / "track.png", result.estimates, truth, title="aim-mav demo")
    print(f"tracked: {len(result.estimates)} estimates -> {out / 'track.csv'}, {out / 'track.png'}")
    print(f"error against truth: mean 3-D {error_stats(truth_errors_m(result, truth)).row()}")

    streamed = stream_to_mock(result.estimates, flavor=args.flavor, origin=scenario.site.origin,
                              tlog=out / "demo.tlog", gcs=args.gcs)
    rep = streamed.report
    reasons = ", ".join(f"{k}: {v}" for k, v in rep.rejected.items()) or "none"
    print(f"MAVLink: {streamed.summary.n_sent} estimates sent to a mock {args.flavor}; "
          f"{rep.n_accepted} messages accepted, {rep.n_rejected} rejected ({reasons}); tlog {out / 'demo.tlog'}")
    return 0
