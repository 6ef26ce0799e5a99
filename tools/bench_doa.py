"""DoA per 50 ms frame on simulated 6-mic recordings: ours vs pyroomacoustics SRP-PHAT / NormMUSIC.

Scenes: a drone (77 dB SPL at 1 m, DJI-Mini-2-like harmonics + rotor broadband) at ranges
2-8 m and elevations 10-75 deg around a ReSpeaker 6-mic ring, with diffuse ambient noise
(50 dB SPL, pink) and microphone self-noise (38 dB SPL); (a) free field with exact
fractional delays (tests/frontend/frontend_synth.py), (b) a reverberant shoebox room
(pyroomacoustics image sources, 12 x 9 x 4 m, RT60 ~0.6 s as measured by pyroomacoustics)
with a static source, the array lying on the floor (2 cm up, its open side +z) or on a
1 m stand (the floor echo then comes from below the array plane, which a planar array
folds onto the open side: a bias no per-frame method removes); (c) the project's
simulator (aim_mav.sim) in the same room with first-order reflections. Every method sees the same frames (pyroomacoustics, at ~300 ms per frame, only the first
frames of each scene; ours is also shown on exactly those); errors are per frame (no
tracking). pyroomacoustics runs on its 2-degree grid with 512-point STFTs over the 50 ms
frame, in its default 0.4-6 kHz band and in our 1-12 kHz band.

    python tools/bench_doa.py [--quick]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "frontend"))

import frontend_synth as synth  # noqa: E402

from aim_mav.config import load_geometry  # noqa: E402
from aim_mav.frontend import DoaConfig, DoaEstimator, iter_frames  # noqa: E402

FS = 48000
C = 343.0
ROOM_M = np.array([12.0, 9.0, 4.0])


def scene_params(rng: np.random.Generator, n: int, centre: np.ndarray | None = None):
    out = []
    while len(out) < n:
        az = rng.uniform(-180, 180)
        el = rng.uniform(10, 75)
        r = rng.uniform(2, 8)
        if centre is not None:
            src = centre + synth.direction(az, el) * r
            if not (np.all(src > 0.4) and np.all(src < ROOM_M - 0.4)):
                continue
        out.append((az, el, r))
    return out


def free_field_scenes(rng, n_scenes: int, duration_s: float):
    g = load_geometry("respeaker_6mic")
    scenes = []
    for az, el, r in scene_params(rng, n_scenes):
        x = synth.render(rng, g.mics_m, synth.direction(az, el) * r, fs=FS, duration_s=duration_s, c=C)
        scenes.append(("free field", az, el, r, x))
    return scenes


def room_scenes(rng, n_scenes: int, duration_s: float, *, height_m: float, rt60_s: float = 0.45):
    """pyroomacoustics shoebox; inverse Sabine for ``rt60_s`` measures ~0.6 s with air absorption."""
    import pyroomacoustics as pra

    g = load_geometry("respeaker_6mic")
    centre = np.array([3.0, 3.0, height_m])
    e_abs, max_order = pra.inverse_sabine(rt60_s, ROOM_M)
    scenes = []
    rt_measured = []
    for az, el, r in scene_params(rng, n_scenes, centre):
        room = pra.ShoeBox(ROOM_M, fs=FS, materials=pra.Material(e_abs), max_order=max_order, air_absorption=True)
        sig = synth.source_signal(rng, fs=FS, duration_s=duration_s + 0.6)
        room.add_source(centre + synth.direction(az, el) * r, signal=sig)
        room.add_microphone_array((g.mics_m + centre).T)
        room.simulate()
        rt_measured.append(float(np.median(room.measure_rt60())))
        n0 = int(0.5 * FS)
        y = room.mic_array.signals[:, n0 : n0 + int(duration_s * FS)] * 4 * np.pi  # pra's 1/(4 pi r) -> 1/r
        y = y + synth.noise(rng, g.mics_m, y.shape[1], fs=FS, c=C)
        scenes.append((f"room, array {height_m:g} m up", az, el, r, y))
    return scenes, float(np.median(rt_measured))


def sim_scenes(rng, n_scenes: int, duration_s: float, *, height_m: float = 0.02):
    """The project's simulator (aim_mav.sim): DJI Mini 2 rotor sound (hover BPFs with its rpm
    model), static source, first-order image sources of the same 12 x 9 x 4 m room (walls
    0.6, floor 0.7, ceiling 0.5 pressure reflection), air absorption, diffuse ambient 50 dB
    SPL and self-noise 38 dB SPL."""
    from aim_mav.config import Room, load_drone
    from aim_mav.sim import Trajectory, diffuse_noise, propagate, rotor_sound, self_noise

    g = load_geometry("respeaker_6mic")
    prof = load_drone("dji_mini2")
    centre = np.array([3.0, 3.0, height_m])
    room = Room((0.0, 0.0, 0.0), tuple(ROOM_M), {"floor": 0.7, "ceiling": 0.5, "west": 0.6, "east": 0.6, "south": 0.6, "north": 0.6})
    scenes = []
    n = int(duration_s * FS)
    for az, el, r in scene_params(rng, n_scenes, centre):
        t_ctrl = np.array([0.0, duration_s + 1.0])
        bpf = prof.hover_bpf_hz * (1 + 0.003 * rng.standard_normal((prof.n_rotors, 1))) * np.ones((1, 2))
        p1 = rotor_sound(t_ctrl, bpf, prof, sample_rate_hz=FS, t0_s=0.0, n_samples=n + FS // 2, rng=rng)
        (y,) = propagate(p1, Trajectory.static(centre + synth.direction(az, el) * r), [g.mics_m + centre],
                         sample_rate_hz=FS, n_samples=n, speed_of_sound_m_s=C, out_t0_s=0.1, room=room)
        y = np.asarray(y, float) + diffuse_noise(50.0, g.mics_m, n, sample_rate_hz=FS, speed_of_sound_m_s=C, rng=rng)
        y += self_noise(38.0, len(g.mics_m), n, rng)
        scenes.append(("aim_mav.sim room, array 0.02 m up", az, el, r, y))
    return scenes


def ours(config: DoaConfig):
    g = load_geometry("respeaker_6mic")
    est = DoaEstimator(g, sample_rate_hz=FS, speed_of_sound_m_s=C, n_samples=int(0.05 * FS), config=config)

    def run(frame):
        d = est.estimate(est.spectra(frame))
        return d.azimuth_rad, d.elevation_rad

    return run


def pra_method(name: str, grid_deg: float = 2.0, freq_range=(400.0, 6000.0)):
    import pyroomacoustics as pra

    g = load_geometry("respeaker_6mic")
    nfft = 512
    az = np.radians(np.arange(-180, 180, grid_deg))
    col = np.radians(np.arange(15, 90 + 1e-9, grid_deg))  # colatitude 15..90 deg = elevation 0..75
    doa = pra.doa.algorithms[name](g.mics_m.T, FS, nfft, c=C, num_src=1, azimuth=az, colatitude=col, dim=3)

    def run(frame):
        x = frame - frame.mean(axis=1, keepdims=True)
        X = np.array([pra.transform.stft.analysis(ch, nfft, nfft // 2).T for ch in x])  # (M, F, S)
        doa.locate_sources(X, num_src=1, freq_range=list(freq_range))
        return float(doa.azimuth_recon[0]), float(np.pi / 2 - doa.colatitude_recon[0])

    return run


def evaluate(methods: dict, scenes, *, frames_per_scene: int | None = None, pra_frames: int = 2):
    """{method: {'az': [...], 'el': [...], 'ms': [...], 'kind': [...]}} over the same frames."""
    res = {k: {"az": [], "el": [], "ms": [], "kind": [], "pra_frame": []} for k in methods}
    for kind, az, el, r, x in scenes:
        frames = list(iter_frames(x, FS))[:frames_per_scene]
        for i, (_, fr) in enumerate(frames):
            for name, fn in methods.items():
                if name.startswith("pra") and i >= pra_frames:
                    continue
                t0 = time.perf_counter()
                a, e = fn(fr)
                res[name]["ms"].append(1e3 * (time.perf_counter() - t0))
                res[name]["az"].append(synth.angle_error_deg(a, az))
                res[name]["el"].append(abs(np.degrees(e) - el))
                res[name]["kind"].append(kind)
                res[name]["pra_frame"].append(i < pra_frames)
    return res


def table(res, kinds) -> list[str]:
    lines = [f"{'method':<26}{'frames':>7}{'az med':>8}{'az p90':>8}{'el med':>8}{'el p90':>8}{'ms/frame':>10}"]
    for kind in kinds:
        lines.append(f"-- {kind}")
        for name, r in res.items():
            m = np.array([k == kind for k in r["kind"]])
            if not m.any():
                continue
            a, e, ms = np.array(r["az"])[m], np.array(r["el"])[m], np.array(r["ms"])[m]
            lines.append(
                f"{name:<26}{m.sum():>7}{np.median(a):>8.2f}{np.percentile(a, 90):>8.2f}"
                f"{np.median(e):>8.2f}{np.percentile(e, 90):>8.2f}{np.median(ms):>10.2f}"
            )
            if name.startswith("ours (srp"):
                mp = m & np.array(r["pra_frame"])
                a, e, ms = np.array(r["az"])[mp], np.array(r["el"])[mp], np.array(r["ms"])[mp]
                lines.append(
                    f"{'  same frames as pra':<26}{mp.sum():>7}{np.median(a):>8.2f}{np.percentile(a, 90):>8.2f}"
                    f"{np.median(e):>8.2f}{np.percentile(e, 90):>8.2f}{np.median(ms):>10.2f}"
                )
    return lines


def run_all(quick: bool = False, seed: int = 20261214, *, ours_only: bool = False) -> list[str]:
    rng = np.random.default_rng(seed)
    n_ff, n_room, dur = (6, 3, 0.5) if quick else (16, 8, 1.0)
    scenes = free_field_scenes(rng, n_ff, dur)
    rs1, rt1 = room_scenes(rng, n_room, dur, height_m=0.02)
    rs2, rt2 = room_scenes(rng, n_room, dur, height_m=1.0)
    scenes += rs1 + rs2
    try:
        scenes += sim_scenes(rng, n_room, dur)
    except Exception as err:  # the simulator is young: report, do not hide the other figures
        print(f"(aim_mav.sim scenes skipped: {type(err).__name__}: {err})")
    methods = {
        "ours (srp+newton)": ours(DoaConfig()),
        "ours (srp, no echo cancel)": ours(DoaConfig(echo_cancel=0)),
        "ours (ls, no refine)": ours(DoaConfig(method="ls", refine=False)),
        "ours (ls, 3 diagonals)": ours_diagonals(),
        "pra SRP-PHAT 2deg": pra_method("SRP"),
        "pra NormMUSIC 2deg": pra_method("NormMUSIC"),
        "pra SRP-PHAT 2deg 1-12k": pra_method("SRP", freq_range=(1000.0, 12000.0)),
        "pra NormMUSIC 2deg 1-12k": pra_method("NormMUSIC", freq_range=(1000.0, 12000.0)),
    }
    if ours_only:
        methods = {k: v for k, v in methods.items() if not k.startswith("pra")}
    res = evaluate(methods, scenes, pra_frames=1 if quick else 2)
    kinds = ["free field", "room, array 0.02 m up", "room, array 1 m up", "aim_mav.sim room, array 0.02 m up"]
    lines = [f"DoA per 50 ms frame, 6-mic ring; room RT60 measured {rt1:.2f} s / {rt2:.2f} s (pyroomacoustics)"]
    lines += table(res, kinds)
    # the Must-show figure: all pyroomacoustics/free-field frames together
    for name in ("ours (srp+newton)",):
        r = res[name]
        m = np.array([k in ("free field", "room, array 0.02 m up") for k in r["kind"]])
        a, e = np.array(r["az"])[m], np.array(r["el"])[m]
        lines.append(f"{name}, free field + room (array on the floor), {m.sum()} frames: azimuth median {np.median(a):.2f} "
                     f"p90 {np.percentile(a, 90):.2f} deg, elevation median {np.median(e):.2f} deg "
                     "(targets <= 0.5 / <= 1.5 / <= 1.0)")
    return lines


def ours_diagonals():
    """The paper's front end on a 6-mic ring: GCC-PHAT on the three diagonal pairs only, LS."""
    from aim_mav.frontend.doa import _phat, _table_peaks, gcc_table, ls_doa

    g = load_geometry("respeaker_6mic")
    est = DoaEstimator(g, sample_rate_hz=FS, speed_of_sound_m_s=C, n_samples=int(0.05 * FS), config=DoaConfig(method="ls", refine=False))
    diag = np.array([k for k, (i, j) in enumerate(est.pairs) if j - i == 3])

    def run(frame):
        spec = est.spectra(frame)
        p = est.pairs[diag]
        ch = _phat(spec[p[:, 0]] * np.conj(spec[p[:, 1]]), 1.0)
        table = gcc_table(ch * est.coarse_w[diag], est.lag_exp_all)
        lag, _ = _table_peaks(table, est.lmax, est.max_lag[diag], est.coarse_norm[diag])
        az, el, _ = ls_doa(est.diff_m[diag], lag / FS, C)
        return az, el

    return run


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--ours-only", action="store_true", help="skip the (slow) pyroomacoustics methods")
    a = ap.parse_args()
    print("\n".join(run_all(a.quick, ours_only=a.ours_only)))
