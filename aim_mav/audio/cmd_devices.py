"""``aim-mav devices``: list capture devices, recognise the known arrays, check 48 kHz.

For every PortAudio input device: its index, name, host API and channel count; which
known array it is (:data:`aim_mav.audio.devices.KNOWN_ARRAYS`); whether PortAudio accepts
the channels that array needs at the rate (``sounddevice.check_input_settings``); and the
``arrays:`` entry to put in a site file. With ``--site`` it checks that site's arrays
instead, and exits with status 2 if one cannot be captured (missing device, too few
channels, unsupported rate).
"""

from __future__ import annotations

import argparse

from aim_mav.errors import AimError, AudioFormatError

__all__ = ["add_arguments", "run", "describe_devices"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--rate", type=int, default=48000, metavar="HZ", help="sample rate to check (default 48000)")
    parser.add_argument("--site", metavar="SITE.yaml", help="check the devices this site file names, then exit")
    parser.add_argument("--rescan", action="store_true", help="re-initialise PortAudio first (after plugging a device)")


def describe_devices(rate_hz: int = 48000) -> list[str]:
    """Lines describing every input device and a site-file entry for each known array."""
    from aim_mav.audio.devices import check_capture, list_input_devices, recognise

    devices = list_input_devices()
    lines = [f"{len(devices)} input device{'s' if len(devices) != 1 else ''} (PortAudio)"]
    entries = []
    for d in devices:
        lines.append(f"[{d.index}] {d.name}  ({d.hostapi}, {d.max_input_channels} in, default {d.default_samplerate_hz:g} Hz)")
        k = recognise(d)
        if k is None:
            try:
                check_capture(d, channels=min(d.max_input_channels, 8), sample_rate_hz=rate_hz)
                ok = f"captures {min(d.max_input_channels, 8)} ch at {rate_hz} Hz"
            except AimError as err:
                ok = f"NOT usable at {rate_hz} Hz: {err}"
            lines.append(f"      not a known array; {ok}; a generic array needs a geometry file with its channel map")
            continue
        try:
            check_capture(d, channels=k.device_channels, sample_rate_hz=rate_hz)
        except AudioFormatError as err:
            lines.append(f"      {k.label} ({k.geometry}) but NOT usable: {err}")
            continue
        lines.append(
            f"      {k.label}: geometry {k.geometry}, {k.device_channels} ch at {rate_hz} Hz OK, "
            f"mics on channels {list(k.mic_channels)}" + (f" ({k.note})" if k.note else "")
        )
        entries.append((d, k))
    if entries:
        lines.append("")
        lines.append("site file (measure position_m and yaw_deg of each array):")
        lines.append("arrays:")
        for i, (d, k) in enumerate(entries, start=1):
            lines += [
                f"  - id: a{i}",
                f"    geometry: {k.geometry}",
                f"    device: \"{d.stable_name}\"",
                f"    channels: {list(k.mic_channels)}",
                "    position_m: [0.0, 0.0, 0.0]",
                "    yaw_deg: 0.0",
            ]
    elif not devices:
        lines.append("no input devices: is the array plugged in, its driver loaded (arecord -l)?")
    return lines


def check_site(site_ref: str, rate_hz: int) -> list[str]:
    """One line per array of a site: the device it resolved to; raises on the first failure."""
    from aim_mav.audio.devices import check_capture, resolve_device
    from aim_mav.config import load_site

    site = load_site(site_ref)
    lines = [f"site {site.name}: {len(site.arrays)} array{'s' if len(site.arrays) != 1 else ''}"]
    for a in site.arrays:
        what = f"{site.source}: array {a.id}"
        dev = resolve_device(a.device, geometry=a.geometry.name, what=what)
        need = max(a.channels) + 1
        n_open = a.geometry.device_channels if dev.max_input_channels >= a.geometry.device_channels >= need else need
        check_capture(dev, channels=n_open, sample_rate_hz=rate_hz, what=what)
        lines.append(f"  {a.id}: [{dev.index}] {dev.name}: {n_open} ch at {rate_hz} Hz OK, mics on channels {list(a.channels)}")
    return lines


def run(args: argparse.Namespace) -> int:
    from aim_mav.audio.devices import rescan

    if args.rescan:
        rescan()
    lines = check_site(args.site, args.rate) if args.site else describe_devices(args.rate)
    print("\n".join(lines))
    return 0
