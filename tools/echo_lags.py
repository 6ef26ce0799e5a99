#!/usr/bin/env python3
"""Which echoes the DoA front end's echo canceller finds, against a rendered recording's truth.

Per window of the first array, the canceller's echo lags (median over the microphones) are
matched to the ceiling image's lag predicted from truth, ``|p' - a| - |p - a|`` with
``p' = (x, y, 2 H - z)``, and to the rotors' own period (fs / BPF). Printed by horizontal
range: how often some echo slot holds the ceiling's lag (within 15 samples), how far off
it is (median and interquartile range, samples), and the range error that offset would be
if that lag were used as a range measurement (it changes by ``d lag / d r`` per metre).
The ceiling's lag lifts a far drone's elevation when left uncancelled, and would carry
its range where the elevation carries little (a floor array at 8° elevation).

    python tools/echo_lags.py MANIFEST.yaml --ceiling-m 5.0 [--skip-bpf] [--every 4]
"""

from __future__ import annotations

import argparse
import dataclasses
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from aim_mav.audio import open_recording  # noqa: E402
from aim_mav.formats import read_truth  # noqa: E402
from aim_mav.frontend import DoaConfig, FrontEnd, FrontEndConfig, iter_frames  # noqa: E402
from aim_mav.frontend.level import check_input  # noqa: E402

RANGE_BINS_M = ((0, 6), (6, 8), (8, 10), (10, 13), (13, 30))


def _lag_m(p: np.ndarray, centre: np.ndarray, ceiling_m: float) -> float:
    """The ceiling image's path minus the direct path (m)."""
    image = np.array([p[0], p[1], 2.0 * ceiling_m - p[2]])
    return float(np.linalg.norm(image - centre) - np.linalg.norm(p - centre))


def rows(manifest: str, ceiling_m: float, skip_bpf: bool, every: int) -> np.ndarray:
    """Per analysed window: (horizontal range m, matched (0/1), lag - predicted (samples),
    d lag / d r (samples per m), period matched (0/1))."""
    rec = open_recording(manifest)
    m = rec.manifest
    truth = read_truth(m.truth_csv)
    arr = m.arrays[0]
    centre = np.asarray(arr.placement.position_m, dtype=float)
    fs, c = m.sample_rate_hz, m.speed_of_sound_m_s
    cfg = FrontEndConfig(doa=dataclasses.replace(DoaConfig(), echo_skip_bpf=skip_bpf))
    fe = FrontEnd(arr.placement.geometry, sample_rate_hz=fs, speed_of_sound_m_s=c, drone=m.drone,
                  array_id=arr.id, units=m.units, config=cfg)
    out = []
    for k, (t, frame) in enumerate(iter_frames(rec.read_array(arr.id, dtype=np.float32), fs)):
        bpf = fe.bpf.previous_hz
        if k % every == 0 and fe.doa.echo is not None:
            chk = check_input(frame, n_window=fe.n_window, p_ref=fe.p_ref, silence_db=fe.silence_db,
                              dead_mic_db=fe.config.dead_mic_db, clip_fraction=fe.config.clip_fraction)
            info: list = []
            period = fs / bpf if (skip_bpf and bpf) else None
            fe.doa.echo(chk.audio, info=info, period_samples=period)
            t_mid = t + 0.5 * len(frame[0]) / fs
            p = truth.position_at(np.array([t_mid]))[0]
            p = truth.position_at(np.array([t_mid - np.linalg.norm(p - centre) / c]))[0]
            if p[2] > 0.5:
                pred = _lag_m(p, centre, ceiling_m) * fs / c
                r_h = float(np.hypot(*(p[:2] - centre[:2])))
                dp = np.array([*(0.01 * (p[:2] - centre[:2]) / max(r_h, 1e-6)), 0.0])
                slope = (_lag_m(p + dp, centre, ceiling_m) - _lag_m(p, centre, ceiling_m)) / 0.01 * fs / c
                found = [float(np.median(lag)) for lag, b in info if np.median(b) > 0]
                off = min(found, key=lambda x: abs(x - pred), default=np.nan) - pred
                per = bool(bpf) and any(min(abs(x - j * fs / bpf) for j in (1, 2, 3)) < 3.0 for x in found)
                out.append((r_h, float(abs(off) < 15.0), off, slope, float(per)))
        fe.process(t, frame)
    return np.array(out)


def report(a: np.ndarray, label: str) -> list[str]:
    lines = [f"{label}: {len(a)} airborne windows analysed",
             f"  {'range m':>8}{'windows':>9}{'ceiling found':>15}{'offset med':>12}{'IQR':>7}"
             f"{'range err m':>13}{'period taken':>14}"]
    for lo, hi in RANGE_BINS_M:
        k = (a[:, 0] >= lo) & (a[:, 0] < hi)
        if not k.any():
            continue
        hit = k & (a[:, 1] > 0)
        if hit.any():
            off = a[hit, 2]
            med, iqr = np.median(off), np.subtract(*np.percentile(off, [75, 25]))
            err = f"{abs(med / np.median(a[hit, 3])):>13.3f}"
            stats = f"{med:>+12.2f}{iqr:>7.2f}"
        else:
            stats, err = f"{'-':>12}{'-':>7}", f"{'-':>13}"
        lines.append(f"  {f'{lo}-{hi}':>8}{k.sum():>9}{np.mean(a[k, 1]):>15.0%}{stats}{err}{np.mean(a[k, 4]):>14.0%}")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("manifest")
    ap.add_argument("--ceiling-m", type=float, required=True, help="the room's ceiling height (site frame, m)")
    ap.add_argument("--skip-bpf", action="store_true", help="also with DoaConfig.echo_skip_bpf")
    ap.add_argument("--every", type=int, default=4, help="analyse every n-th window")
    a = ap.parse_args()
    out = []
    for skip in [False, True] if a.skip_bpf else [DoaConfig().echo_skip_bpf]:
        out += report(rows(a.manifest, a.ceiling_m, skip, max(a.every, 1)), f"echo_skip_bpf={skip}")
    print("\n".join(out))


if __name__ == "__main__":
    main()
