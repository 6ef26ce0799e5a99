#!/usr/bin/env python3
"""Play a recording on fake ALSA capture arrays, for `aim-mav devices` / `aim-mav run` without hardware.

    python tools/alsa/fake_arrays.py REC/manifest.yaml --dir /tmp/aimfake [--loop] [--speed 1]

creates one fake device per manifest array (``aimfake_<id>``: an ALSA ``file`` PCM
reading a FIFO, see aim_mav/audio/alsa_fake.py) in a private ALSA config under ``--dir``,
writes ``--dir/site.yaml`` naming those devices, and feeds the recording at real time
until Ctrl-C. In another shell::

    export XDG_CONFIG_HOME=/tmp/aimfake       # only that shell sees the fake devices
    aim-mav devices --site /tmp/aimfake/site.yaml
    aim-mav run --site /tmp/aimfake/site.yaml --mavlink udpout:127.0.0.1:14550

Like a real array, audio nobody reads is dropped (not queued). Your ~/.asoundrc is not
touched. Stop the capture before this script: a capture stream whose FIFO has no writer
reads stale data at full speed.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path

import yaml

from aim_mav.audio.alsa_fake import replay_manifest_live


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("manifest")
    ap.add_argument("--dir", required=True, help="folder for the ALSA config, FIFOs and site.yaml")
    ap.add_argument("--loop", action="store_true", help="repeat the recording forever")
    ap.add_argument("--speed", type=float, default=1.0)
    ap.add_argument("--block", type=int, default=480, help="= the capture's blocksize_frames (default 480)")
    args = ap.parse_args(argv)

    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    root = Path(args.dir).resolve()
    # max_queued_s: audio nobody reads is dropped, as a real device does
    with replay_manifest_live(args.manifest, root, speed=args.speed, loop=args.loop, chunk_frames=args.block,
                              max_queued_s=0.1) as rep:
        site = {
            "name": rep.site.name,
            "temperature_c": rep.site.temperature_c,
            "arrays": [
                {"id": a.id, "geometry": a.geometry.source or a.geometry.name, "device": a.device,
                 "channels": list(a.channels), "position_m": list(a.position_m), "yaw_deg": a.yaw_deg}
                for a in rep.site.arrays
            ],
        }
        (root / "site.yaml").write_text(yaml.safe_dump(site, sort_keys=False), encoding="utf-8")
        rep.start()
        print(f"playing {rep.duration_s:.1f} s of {args.manifest} on "
              f"{', '.join(a.device for a in rep.site.arrays)}{' (looped)' if args.loop else ''}")
        print(f"units: {rep.units}; captured full scale x {rep.units_per_full_scale:.6g} = recording units")
        print(f"in another shell:  export XDG_CONFIG_HOME={root}")
        print(f"                   aim-mav devices --site {root / 'site.yaml'}")
        stop.wait()
        rep.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
