"""Per-frame DoA error of the front end on a rendered recording with truth, by true elevation.

The signed elevation error at low elevation is what limits single-array range from
elevation (``r_h = dz / tan(el)``); a ceiling image biases it upward. Truth is the
drone's position at the emission time of the sound heard (``t - r / c``), in the array
frame; only airborne frames (z > 0.5 m) count.

    python tools/doa_bias.py MANIFEST.yaml [--echo-cancel N ...] [--skip-bpf]

e.g. ``--echo-cancel 2 0`` prints the default and the front end without echo cancellation;
``--skip-bpf`` adds each with the rotors' own period left out of the echo search.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from aim_mav.audio import open_recording  # noqa: E402
from aim_mav.formats import read_truth  # noqa: E402
from aim_mav.frontend import DoaConfig, FrontEndConfig, observe  # noqa: E402

BINS_DEG = ((0, 8), (8, 12), (12, 20), (20, 40), (40, 90))


def errors(manifest: str, config: FrontEndConfig) -> np.ndarray:
    """Rows (true elevation deg, azimuth error deg, signed elevation error deg, quality)."""
    rec = open_recording(manifest)
    truth = read_truth(rec.manifest.truth_csv)
    c0 = rec.manifest.speed_of_sound_m_s
    rows = []
    for t, obs in observe(rec, config=config):
        for o in obs:
            if o.doa is None:
                continue
            pl = rec.manifest.array(o.array_id).placement
            centre = np.array(pl.position_m)
            p = truth.position_at(t)[0]
            p = truth.position_at(t - np.linalg.norm(p - centre) / c0)[0]
            if p[2] <= 0.5:
                continue
            v = pl.rotation.T @ (p - centre)
            az = np.degrees(np.arctan2(v[1], v[0]))
            el = np.degrees(np.arcsin(v[2] / np.linalg.norm(v)))
            daz = (np.degrees(o.doa.azimuth_rad) - az + 180) % 360 - 180
            rows.append((el, daz, np.degrees(o.doa.elevation_rad) - el, o.doa.quality))
    return np.array(rows)


def report(a: np.ndarray, label: str) -> list[str]:
    lines = [f"{label}: {len(a)} airborne frames; azimuth |err| median {np.median(abs(a[:, 1])):.2f} p90 "
             f"{np.percentile(abs(a[:, 1]), 90):.2f} deg; elevation |err| median {np.median(abs(a[:, 2])):.2f} "
             f"(signed {np.median(a[:, 2]):+.2f}) p90 {np.percentile(abs(a[:, 2]), 90):.2f} deg",
             f"  {'true el':>9}{'frames':>8}{'el signed med':>15}{'el |err| med':>14}{'az |err| med':>14}"]
    for lo, hi in BINS_DEG:
        m = (a[:, 0] >= lo) & (a[:, 0] < hi)
        if m.any():
            lines.append(f"  {f'{lo}-{hi}':>9}{m.sum():>8}{np.median(a[m, 2]):>+15.2f}{np.median(abs(a[m, 2])):>14.2f}"
                         f"{np.median(abs(a[m, 1])):>14.2f}")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("manifest")
    ap.add_argument("--echo-cancel", type=int, nargs="+", default=[DoaConfig().echo_cancel])
    ap.add_argument("--skip-bpf", action="store_true",
                    help="also each with DoaConfig.echo_skip_bpf (the rotors' period not searched for echoes)")
    a = ap.parse_args()
    out = []
    for n in a.echo_cancel:
        for skip in [False, True] if a.skip_bpf else [DoaConfig().echo_skip_bpf]:
            cfg = FrontEndConfig(doa=DoaConfig(echo_cancel=n, echo_skip_bpf=skip))
            out += report(errors(a.manifest, cfg), f"echo_cancel={n}, echo_skip_bpf={skip}")
    print("\n".join(out))


if __name__ == "__main__":
    main()
