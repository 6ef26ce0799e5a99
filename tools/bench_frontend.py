"""Every "Must show" figure of the front-end issue, measured in one run.

1. Real recordings (../shared/data): crazyflie propeller clips, median per-frame BPF
   (50 ms) against a whole-clip harmonic fit (the same harmonic estimator on one 5 s
   window: 0.2 Hz bins); motor throttle clips, median BPF per level against throttle.
2. Synthetic two-family detection at 10 dB SNR, BPF ~330 Hz, 50 ms windows.
3. DoA per 50 ms frame (tools/bench_doa.py: ours vs pyroomacoustics SRP-PHAT/NormMUSIC).
4. Speed: the whole FrontEnd.process per 50 ms 6-channel window, one core, median.

SNR in (2) is the harmonic (tonal) power over the white-noise power within 0-4 kHz.

    python tools/bench_frontend.py [--quick] [--only real|families|doa|speed]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "frontend"))
sys.path.insert(0, str(REPO / "tools"))

import bench_doa  # noqa: E402
import frontend_synth as synth  # noqa: E402

from aim_mav.audio import read_wav  # noqa: E402
from aim_mav.config import load_drone, load_geometry  # noqa: E402
from aim_mav.frontend import BpfAnalyzer, BpfConfig, DoaConfig, FrontEnd, FrontEndConfig, iter_frames  # noqa: E402

DATA = REPO.parent / "shared" / "data"


def clip_bpf(path: Path, config: BpfConfig = BpfConfig(), **kw) -> tuple[float, np.ndarray]:
    """Per-frame BPF (50 ms hops) and the whole-clip harmonic fit with the same search options."""
    fs, x = read_wav(path)
    an = BpfAnalyzer(fs, config=config, **kw)
    per_frame = np.array([an.update(fr[0]).bpf_hz for _, fr in iter_frames(x[0], fs)])
    whole = BpfConfig(**{**config.__dict__, "window_s": len(x[0]) / fs})
    ref = BpfAnalyzer(fs, config=whole, **kw).update(x[0]).bpf_hz
    return ref, per_frame


def crazyflie() -> list[str]:
    prof = load_drone("crazyflie21")
    lines = ["1a. Crazyflie propeller clips (44.1 kHz): median per-frame BPF (50 ms hops, 0.1 s frequency window)",
             "    vs a harmonic fit over the whole 5 s clip (the harmonic estimator on one 5 s window, crazyflie21 range)",
             f"{'clip':<10}{'ref Hz':>9}{'median':>9}{'err %':>8}{'p10':>8}{'p90':>8}   | generic range: {'median':>7}{'err %':>8}"]
    ok_p = ok_g = 0
    files = sorted((DATA / "crazyflie_propellers").glob("*.wav"))
    for f in files:
        ref, v = clip_bpf(f, search_hz=prof.bpf_range_hz, n_blades=prof.n_blades)
        _, vg = clip_bpf(f)
        e = 100 * (np.nanmedian(v) / ref - 1)
        eg = 100 * (np.nanmedian(vg) / ref - 1)
        ok_p += abs(e) <= 0.5
        ok_g += abs(eg) <= 0.5
        lines.append(f"{f.stem:<10}{ref:>9.1f}{np.nanmedian(v):>9.1f}{e:>8.2f}{np.nanpercentile(v, 10):>8.1f}"
                     f"{np.nanpercentile(v, 90):>8.1f}   | {np.nanmedian(vg):>21.1f}{eg:>8.2f}")
    lines.append(f"within 0.5 %: {ok_p}/{len(files)} clips with --drone crazyflie21; {ok_g}/{len(files)} with the generic range (no profile)")
    return lines


MOTOR_SEARCH_HZ = (40.0, 480.0)  # 1300 KV on 3S (11.1 V): <= 240 rev/s, 2 blades -> BPF <= 480 Hz


def motor(search_hz=MOTOR_SEARCH_HZ, title="search 40-480 Hz from the motor rating (1300 KV, 3S), blade count unknown") -> list[str]:
    lines = [f"1b. Motor throttle clips (48 kHz, {title}): median BPF per clip"]
    rows = []
    for f in sorted((DATA / "motor_throttle_clips").glob("*.wav")):
        thr = int(f.stem.split("_")[-2].rstrip("pct"))
        _, v = clip_bpf(f, search_hz=search_hz)
        rows.append((thr, f.stem, float(np.nanmedian(v)), float(np.mean(np.isfinite(v)))))
    k = np.median([b / t for t, _, b, _ in rows])
    for t, name, b, fin in rows:
        r = b / (k * t)
        tag = "ok" if 0.75 <= r <= 1.33 else ("OCTAVE?" if (abs(np.log2(r)) > 0.75) else "off")
        lines.append(f"  {name:<28} throttle {t:>3} %  BPF {b:>7.1f} Hz  BPF/(k*throttle) {r:5.2f}  {tag:<7}"
                     f"  frames with a comb {100 * fin:3.0f} %")
    good = sum(0.75 <= b / (k * t) <= 1.33 for t, _, b, _ in rows)
    lines.append(f"  k = median(BPF/throttle) = {k:.2f} Hz per %; {good}/{len(rows)} clips within -25/+33 % of proportional")
    return lines


def families(n_frames: int) -> list[str]:
    rng = np.random.default_rng(5)
    fs = 48000
    lines = ["2. Synthetic families at 10 dB SNR (BPF ~330 Hz, 50 ms hops, DJI-Mini-2 harmonics, 0.3 % rpm wander per rotor)"]

    def mono(rotors):
        x = synth.render(rng, np.zeros((1, 3)), np.array([1.0, 0, 0]), fs=fs, duration_s=n_frames * 0.05,
                         rotors=rotors, ambient_db=None, self_noise_db=None, broadband_db=-40.0, rpm_jitter=0.003)[0]
        return x + rng.standard_normal(len(x)) * np.sqrt(np.mean(x**2) / 10.0 * (fs / 2) / 4000.0)

    sigs = {split: mono((synth.Rotor(330.0 - split / 2),) * 2 + (synth.Rotor(330.0 + split / 2),) * 2)
            for split in (15.0, 20.0, 30.0, 40.0)}
    single = mono((synth.Rotor(330.0),) * 4)
    for cfg, label in ((BpfConfig(), "frequency window 0.1 s (default; +25 ms latency)"),
                       (BpfConfig(window_s=0.05), "frequency window 0.05 s (= the DoA window)")):
        lines.append(f"  {label}:")
        for split, x in sigs.items():
            lo, hi = 330.0 - split / 2, 330.0 + split / 2
            an = BpfAnalyzer(fs, search_hz=(200.0, 520.0), n_blades=2, config=cfg)
            est = [an.update(fr[0]) for _, fr in iter_frames(x, fs)]
            two = [e for e in est if e.n_peaks == 2]
            err = [max(abs(e.peaks_hz[0] - lo), abs(e.peaks_hz[1] - hi)) for e in two]
            lines.append(f"    split {split:>4.0f} Hz: two families in {100 * len(two) / len(est):5.1f} % of {len(est)} frames"
                         f" (median family error {np.median(err) if err else float('nan'):.2f} Hz)")
        an = BpfAnalyzer(fs, search_hz=(200.0, 520.0), n_blades=2, config=cfg)
        est = [an.update(fr[0]) for _, fr in iter_frames(single, fs)]
        one = np.mean([e.n_peaks == 1 for e in est])
        err = np.median([abs(e.bpf_hz - 330.0) for e in est])
        lines.append(f"    single family: never split in {100 * one:5.1f} % of {len(est)} frames (median BPF error {err:.2f} Hz)")
    return lines


def speed(n_frames: int) -> list[str]:
    """FrontEnd.process per window, default (echo cancellation on) and with it off, interleaved
    frame by frame so that both see the same machine load."""
    rng = np.random.default_rng(9)
    g = load_geometry("respeaker_6mic")
    x = synth.render(rng, g.mics_m, synth.direction(40, 30) * 4.0, duration_s=n_frames * 0.05)
    fes = {k: FrontEnd(g, sample_rate_hz=48000, speed_of_sound_m_s=343.0, drone=load_drone("dji_mini2"), units="pascal",
                       config=FrontEndConfig(doa=DoaConfig(echo_cancel=k)))
           for k in (DoaConfig().echo_cancel, 0)}
    times = {k: [] for k in fes}
    cpu = {k: [] for k in fes}
    for t, fr in iter_frames(x, 48000):
        for k, fe in fes.items():
            t0, c0 = time.perf_counter(), time.thread_time()
            fe.process(t, fr)
            times[k].append(time.perf_counter() - t0)
            cpu[k].append(time.thread_time() - c0)
    load = os.getloadavg()[0]
    fe = fes[DoaConfig().echo_cancel]
    parts = []
    # as FrontEnd.process calls them: the checked frame is DC-free float32
    frame = (x[:, :2400] - x[:, :2400].mean(axis=1, keepdims=True)).astype(np.float32)
    sp = fe.doa.spectra(frame, dc_free=True)
    for fn in (lambda: fe.doa.echo(frame, half_rate=fe.doa._decimate), lambda: fe.doa.spectra(frame, dc_free=True),
               lambda: fe.doa.estimate(sp), lambda: fe.bpf.update(frame[0])):
        tt = []
        for _ in range(100):
            t0 = time.perf_counter()
            fn()
            tt.append(time.perf_counter() - t0)
        parts.append(1e3 * np.median(tt))
    out = []
    for k in fes:
        label = f"echo cancellation {k} echoes" if k else "echo cancellation off"
        out.append(f"   {label:<30} median {1e3 * np.median(times[k]):.3f} ms wall, {1e3 * np.median(cpu[k]):.3f} ms CPU")
    return [f"4. Speed: FrontEnd.process per 50 ms 6-channel window (one thread) over {len(x[0]) // 2400} windows; "
            f"machine load average {load:.1f} on {os.cpu_count()} cores"] + out + [
            f"   parts (wall medians): echo cancel {parts[0]:.3f} ms, spectra incl. echo {parts[1]:.3f} ms, "
            f"DoA {parts[2]:.3f} ms, BPF {parts[3]:.3f} ms"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer frames and scenes")
    ap.add_argument("--only", choices=["real", "families", "doa", "speed"], help="one section of the table")
    a = ap.parse_args()
    warnings.simplefilter("ignore")
    out = []
    if a.only in (None, "real"):
        out += crazyflie()
        out += motor()
        out += motor((80.0, 1500.0), "generic 80-1500 Hz range, no rating")
    if a.only in (None, "families"):
        out += families(60 if a.quick else 200)
    if a.only in (None, "doa"):
        out += ["3. " + line if i == 0 else line for i, line in enumerate(bench_doa.run_all(a.quick))]
    if a.only in (None, "speed"):
        out += speed(40 if a.quick else 200)
    print("\n".join(out))


if __name__ == "__main__":
    main()
