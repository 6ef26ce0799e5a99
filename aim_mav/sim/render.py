"""Render a scenario into a recording: manifest.yaml, one float32 WAV per array, truth.csv.

Signal chain (all in pascal): flight model (:func:`aim_mav.sim.flight.fly`) -> rotor
sound at 1 m (:func:`aim_mav.sim.acoustics.rotor_sound`) -> propagation to every
microphone (:func:`aim_mav.sim.propagation.propagate`: moving source, image sources,
obstacles) + interferers through the same propagation + diffuse ambient noise + mic
self-noise. The recording clock starts at t = 0 at the first sample; the sources are
rendered from before t = 0 (the longest first-order path over c, at least ``LEAD_S``) so
that sound emitted before t = 0 is already on its way.

Random streams are spawned from one ``numpy.random.SeedSequence(seed)``: the same seed
gives the same recording, bit for bit.
"""

from __future__ import annotations

import math
import os
import shutil
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from aim_mav.audio.recording import write_wav
from aim_mav.config import Site, params_dir, speed_of_sound_m_s
from aim_mav.errors import AimWarning, ConfigError
from aim_mav.formats import write_truth
from aim_mav.sim.acoustics import band_noise, diffuse_noise, rotor_sound, self_noise, speech_like, tone
from aim_mav.sim.flight import FlightState, fly, plan_duration_s
from aim_mav.sim.propagation import Trajectory, propagate
from aim_mav.sim.scenario import Scenario

__all__ = ["render", "render_audio", "render_source", "check_geometry", "RenderResult", "LEAD_S", "TRUTH_RATE_HZ"]

LEAD_S = 0.3          # minimum lead-in of the sources (s); larger sites get more
TRUTH_RATE_HZ = 100.0



@dataclass(frozen=True, eq=False)
class RenderResult:
    """Audio per array id [shape=(n_mics, n_samples)] in pascal, and the flight flown."""

    audio: dict[str, np.ndarray]
    flight: FlightState
    sample_rate_hz: int
    duration_s: float


def _duration(scn: Scenario) -> float:
    return scn.duration_s if scn.duration_s is not None else plan_duration_s(list(scn.plan), scn.flight)


def check_geometry(scn: Scenario, state: FlightState) -> None:
    """The flight and the arrays must be inside the room (image sources assume it) and the
    arrays outside every obstacle: a ConfigError naming the scenario otherwise. A flight
    through an obstacle only warns (the acoustics stay defined, the plan is probably wrong).
    """
    room = scn.site.room
    tol = 0.01
    if room is not None:
        lo, hi = np.asarray(room.min_m) - tol, np.asarray(room.max_m) + tol
        out = np.any((state.position_m < lo) | (state.position_m > hi), axis=1) & (state.t_s >= 0)
        if out.any():
            i = int(np.argmax(out))
            raise ConfigError(f"{scn.source}: plan: the drone leaves the room of site '{scn.site.name}' at "
                              f"t={state.t_s[i]:.2f} s, position {np.round(state.position_m[i], 2).tolist()} "
                              f"(room {list(room.min_m)}..{list(room.max_m)})")
        for a in scn.site.arrays:
            m = a.mics_site_m()
            if np.any((m < lo) | (m > hi)):
                raise ConfigError(f"{scn.source}: site: array '{a.id}' at {list(a.position_m)} is outside the room")
    for box in scn.site.obstacles:
        lo, hi = np.asarray(box.min_m), np.asarray(box.max_m)
        for a in scn.site.arrays:
            if np.any(np.all((a.mics_site_m() > lo) & (a.mics_site_m() < hi), axis=1)):
                raise ConfigError(f"{scn.source}: site: array '{a.id}' is inside obstacle '{box.name}'")
        inside = np.all((state.position_m > lo) & (state.position_m < hi), axis=1)
        if inside.any():
            i = int(np.argmax(inside))
            warnings.warn(f"{scn.source}: plan: the drone flies through obstacle '{box.name}' at "
                          f"t={state.t_s[i]:.2f} s", AimWarning, stacklevel=3)


def _lead_s(scn: Scenario, duration_s: float, c: float) -> float:
    """How long before t = 0 the sources must start: the longest first-order path / c.

    Bounded by the farthest flight point (and interferer) from any microphone, plus two
    room diagonals for image paths; at least LEAD_S.
    """
    st = fly(list(scn.plan), scn.drone, start_m=scn.start_m, start_yaw_deg=scn.start_yaw_deg, params=scn.flight,
             duration_s=duration_s)
    pts = np.vstack([st.position_m[:: max(1, st.t_s.size // 2000)]] + [np.asarray([i.position_m]) for i in scn.noise.interferers])
    mics = np.vstack([a.mics_site_m() for a in scn.site.arrays])
    far = float(np.max(np.linalg.norm(pts[:, None, :] - mics[None, :, :], axis=-1)))
    room = scn.site.room
    if room is not None and scn.reflections:
        far += 2.0 * float(np.linalg.norm(np.subtract(room.max_m, room.min_m)))
    return max(LEAD_S, far / c + 0.05)


def render_audio(scn: Scenario, *, seed: int = 0, progress: Callable[[float], None] | None = None) -> RenderResult:
    """Simulate ``scn`` in memory (no files); see :func:`render` for the files."""
    ss = np.random.SeedSequence(seed)
    r_fly, r_rotor, r_intf, r_noise = (np.random.default_rng(s) for s in ss.spawn(4))
    fs = scn.sample_rate_hz
    dur = _duration(scn)
    n = int(round(dur * fs))
    c = speed_of_sound_m_s(scn.temperature_c)
    site = scn.site
    lead = _lead_s(scn, dur, c)
    state = fly(list(scn.plan), scn.drone, start_m=scn.start_m, start_yaw_deg=scn.start_yaw_deg, params=scn.flight,
                rng=r_fly, t_start_s=-lead - 0.05, duration_s=dur + 0.05)
    check_geometry(scn, state)
    n_src = int(round((dur + lead) * fs))
    src = rotor_sound(state.t_s, state.rotor_bpf_hz, scn.drone, sample_rate_hz=fs, t0_s=-lead, n_samples=n_src, rng=r_rotor)
    groups = [a.mics_site_m() for a in site.arrays]
    n_sources = 1 + len(scn.noise.interferers)
    done = [0]

    def sub(frac: float) -> None:
        if progress is not None:
            progress(min(1.0, (done[0] + frac) / n_sources) * 0.95)

    kw = dict(sample_rate_hz=fs, n_samples=n, speed_of_sound_m_s=c, source_t0_s=-lead, room=site.room,
              obstacles=site.obstacles, reflections=scn.reflections, air_absorption=scn.air_absorption)
    outs = propagate(src, Trajectory(state.t_s, state.position_m), groups, progress=sub, **kw)
    for it in scn.noise.interferers:
        done[0] += 1
        if it.kind == "tone":
            s = tone(it.frequency_hz, it.spl_1m_db, sample_rate_hz=fs, t0_s=-lead, n_samples=n_src, rng=r_intf)
        elif it.kind == "band":
            s = band_noise(it.frequency_hz, it.bandwidth_hz, it.spl_1m_db, sample_rate_hz=fs, n_samples=n_src, rng=r_intf)
        else:
            s = speech_like(it.spl_1m_db, sample_rate_hz=fs, n_samples=n_src, rng=r_intf)
        for o, y in zip(outs, propagate(s, Trajectory.static(it.position_m), groups, progress=sub, **kw)):
            o += y
    audio = {}
    for a, o in zip(site.arrays, outs):
        if scn.noise.ambient_db is not None:
            o += diffuse_noise(scn.noise.ambient_db, a.mics_site_m(), n, sample_rate_hz=fs, speed_of_sound_m_s=c,
                               rng=r_noise, slope_db_oct=scn.noise.ambient_slope_db_oct)
        if scn.noise.mic_self_noise_db is not None:
            o += self_noise(scn.noise.mic_self_noise_db, o.shape[0], n, r_noise)
        audio[a.id] = o
    if progress is not None:
        progress(1.0)
    return RenderResult(audio, state, fs, dur)


def render_source(
    source_pa_1m: np.ndarray,
    trajectory: Trajectory | tuple[float, float, float],
    site: Site,
    *,
    sample_rate_hz: int,
    n_samples: int,
    source_t0_s: float = -LEAD_S,
    temperature_c: float | None = None,
    reflections: bool = True,
    air_absorption: bool = True,
) -> dict[str, np.ndarray]:
    """Any source signal (pascal at 1 m; sample k emitted at ``source_t0_s + k / fs``)
    heard by every array of ``site`` through its room and obstacles: array id ->
    [shape=(n_mics, n_samples)], sample j received at j / fs. ``trajectory`` may be a fixed
    position (a static source, e.g. for front-end benchmarks). No noise is added.
    """
    traj = trajectory if isinstance(trajectory, Trajectory) else Trajectory.static(trajectory)
    c = speed_of_sound_m_s(site.temperature_c if temperature_c is None else temperature_c)
    outs = propagate(np.asarray(source_pa_1m, float), traj, [a.mics_site_m() for a in site.arrays],
                     sample_rate_hz=sample_rate_hz, n_samples=n_samples, speed_of_sound_m_s=c,
                     source_t0_s=source_t0_s, room=site.room, obstacles=site.obstacles, reflections=reflections,
                     air_absorption=air_absorption)
    return {a.id: o for a, o in zip(site.arrays, outs)}


def _named_or_copied(source: str, kind: str, name: str, out_dir: Path, copy_as: str) -> str:
    """The name if ``source`` is params/<kind>/<name>.yaml, else a copy beside the manifest."""
    src = Path(source)
    try:
        if src.resolve() == (params_dir() / kind / f"{name}.yaml").resolve():
            return name
    except OSError:
        pass
    shutil.copyfile(src, out_dir / copy_as)
    return copy_as


def render(scenario: Scenario, out_dir: str | os.PathLike[str], *, seed: int = 0,
           progress: Callable[[float], None] | None = None) -> Path:
    """Render ``scenario`` into ``out_dir`` (created); returns the manifest path.

    Writes ``manifest.yaml`` (DESIGN.md "Recording": ``units: pascal``, geometry and drone
    by name, ``channels: [0..n-1]``, temperature, takeoff and route extras), ``<id>.wav``
    per array (float32, pascal, only the microphone channels) and ``truth.csv`` at
    100 Hz (``yaw_deg`` wrapped to [-180, 180); ``motion``: the basic motion of the plan segment being flown; combined moves
    carry their dominant motion, see :class:`aim_mav.sim.flight.Segment`).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    res = render_audio(scenario, seed=seed, progress=progress)
    arrays = []
    for a in scenario.site.arrays:
        wav = f"{a.id}.wav"
        write_wav(out / wav, res.sample_rate_hz, res.audio[a.id].astype(np.float32))
        g = a.geometry
        entry = {
            "id": a.id,
            "geometry": _named_or_copied(g.source, "arrays", g.name, out, f"geometry_{a.id}.yaml"),
            "position_m": [float(v) for v in a.position_m],
            "yaw_deg": float(a.yaw_deg),
        }
        if a.pitch_deg:
            entry["pitch_deg"] = float(a.pitch_deg)
        if a.roll_deg:
            entry["roll_deg"] = float(a.roll_deg)
        entry["wav"] = wav
        entry["channels"] = list(range(g.n_mics))
        arrays.append(entry)
    d = scenario.drone
    manifest: dict = {
        "sample_rate_hz": int(res.sample_rate_hz),
        "temperature_c": float(scenario.temperature_c),
        "drone": _named_or_copied(d.source, "drones", d.name, out, "drone.yaml"),
    }
    if scenario.takeoff_m is not None:
        manifest["takeoff_m"] = [float(v) for v in scenario.takeoff_m]
    manifest["units"] = "pascal"
    manifest["arrays"] = arrays
    if scenario.route_m is not None:
        manifest["route_m"] = [[float(v) for v in row] for row in np.asarray(scenario.route_m)]
    o = scenario.site.origin
    if o is not None:
        manifest["origin"] = {"lat_deg": o.lat_deg, "lon_deg": o.lon_deg, "alt_m": o.alt_m}
    path = out / "manifest.yaml"
    header = f"# aim-mav simulate: scenario {scenario.name} ({scenario.source}), seed {seed}\n"
    path.write_text(header + yaml.safe_dump(manifest, sort_keys=False, default_flow_style=None), encoding="utf-8")
    st = res.flight
    t = np.arange(int(math.floor(res.duration_s * TRUTH_RATE_HZ)) + 1) / TRUTH_RATE_HZ
    idx = np.clip(np.searchsorted(st.t_s, t - 1e-9), 0, st.t_s.size - 1)
    yaw_deg = (np.degrees(np.interp(t, st.t_s, st.yaw_rad)) + 180.0) % 360.0 - 180.0  # [-180, 180)
    write_truth(out / "truth.csv", t, st.position_at(t), yaw_deg,
                [str(m) for m in st.motion[idx]])
    return path
