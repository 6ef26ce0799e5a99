"""Simulator renders for training and testing the identifier (numpy + aim_mav.sim, no torch).

Imported by tools/train_identifier.py, tools/bench_identify.py and the tests; never by
the run-time identifier (aim_mav.identify does not import this module).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from aim_mav.identify.dataset import Clip
from aim_mav.identify.features import FeatureSpec

__all__ = ["random_plan", "render_sim_clip", "other_drones", "sim_clips"]


# --------------------------------------------------------------------------------------


def random_plan(rng: np.random.Generator, profile) -> list:
    """A few random basic motions (hover, vertical, horizontal, yaw, combined moves)."""
    from aim_mav.sim.flight import Segment

    plan = []
    for _ in range(int(rng.integers(2, 5))):
        kind = rng.choice(["hover", "vertical", "horizontal", "yaw", "move"], p=[0.25, 0.15, 0.25, 0.15, 0.2])
        speed = float(rng.uniform(0.3, 2.5))
        if kind == "hover":
            plan.append(Segment("hover", duration_s=float(rng.uniform(0.5, 2.0))))
        elif kind == "vertical":
            plan.append(Segment("vertical", delta_m=(0.0, 0.0, float(rng.uniform(-1.5, 1.5))), speed_m_s=min(speed, 1.5)))
        elif kind == "horizontal":
            a = rng.uniform(0, 2 * np.pi)
            r = float(rng.uniform(0.5, 3.0))
            plan.append(Segment("horizontal", delta_m=(r * math.cos(a), r * math.sin(a), 0.0), speed_m_s=speed))
        elif kind == "yaw":
            plan.append(Segment("yaw", yaw_delta_deg=float(rng.uniform(-180, 180)), yaw_rate_deg_s=float(rng.uniform(20, 90))))
        else:
            a = rng.uniform(0, 2 * np.pi)
            r = float(rng.uniform(0.5, 3.0))
            plan.append(Segment("move", delta_m=(r * math.cos(a), r * math.sin(a), float(rng.uniform(-1, 1))),
                                speed_m_s=speed, yaw_delta_deg=float(rng.uniform(-90, 90))))
    return plan


def render_sim_clip(profile, seed: int, *, duration_s: float, sample_rate_hz: int) -> np.ndarray:
    """One microphone's pressure (Pa) from a random flight of ``profile`` (seeded).

    The drone flies :func:`random_plan`; its rotor sound (pascal at 1 m) propagates as a
    moving source (aim_mav.sim.propagate: delay, 1/r, air absorption) to one microphone
    placed 1.5-8 m from the start (closer when needed so that the drone is audible: its
    level at the microphone at least 3 dB above the ambient noise, 1 m at the closest), in
    a box room with first-order reflections (wall reflection 0.3-0.8) with probability 0.6,
    else in free field. Added: ambient noise
    40-55 dB SPL with a pink-ish tilt, microphone self-noise 35-40 dB SPL, with probability
    0.3 one of the paper's interferer tones (300/600/900 Hz at 50-65 dB) and with
    probability 0.2 speech-like babble (55-65 dB at 1 m, 1.5-4 m away).
    """
    from aim_mav.config import Room
    from aim_mav.sim import acoustics, propagate
    from aim_mav.sim.flight import fly
    from aim_mav.sim.propagation import Trajectory

    rng = np.random.default_rng(seed)
    plan = random_plan(rng, profile)
    st = fly(plan, profile, start_m=(0.0, 0.0, float(rng.uniform(1.0, 2.5))),
             start_yaw_deg=float(rng.uniform(0, 360)), rng=rng)
    t_off = float(rng.uniform(0.0, max(st.duration_s - duration_s, 0.0)))
    n = int(round(duration_s * sample_rate_hz))
    lead_s = 0.1                                       # emission before the first sample heard
    n_src = n + int(lead_s * sample_rate_hz)
    p1m = acoustics.rotor_sound(st.t_s, st.rotor_bpf_hz, profile, sample_rate_hz=sample_rate_hz,
                                t0_s=t_off - lead_s, n_samples=n_src, rng=rng)
    ambient_db = float(rng.uniform(40, 55))
    r_m = float(rng.uniform(1.5, 8.0))
    # an audible drone: its 1 m level minus spreading at least 3 dB above the ambient noise
    r_m = max(1.0, min(r_m, 10 ** ((profile.spl_1m_db - ambient_db - 3.0) / 20.0)))
    az = rng.uniform(0, 2 * np.pi)
    mic = np.array([r_m * math.cos(az), r_m * math.sin(az), float(rng.uniform(0.3, 1.5))])
    room = None
    if rng.uniform() < 0.6:
        pts = np.vstack([st.position_m, mic])
        lo = pts.min(0) - rng.uniform(0.5, 4.0, 3)
        hi = pts.max(0) + rng.uniform(0.5, 4.0, 3)
        lo[2] = 0.0
        hi[2] = max(hi[2], 3.0)
        refl = float(rng.uniform(0.3, 0.8))
        room = Room(tuple(lo), tuple(hi), {s: refl for s in ("floor", "ceiling", "west", "east", "south", "north")})
    traj = Trajectory(st.t_s, st.position_m)
    x = propagate(p1m, traj, [mic[None, :]], sample_rate_hz=sample_rate_hz, n_samples=n, speed_of_sound_m_s=343.0,
                  source_t0_s=t_off - lead_s, out_t0_s=t_off, room=room, reflections=room is not None)[0][0]
    amb = acoustics.coloured_noise(rng, n, sample_rate_hz, slope_db_oct=float(rng.uniform(-5, -2)))[0]
    x = x + acoustics.spl_to_rms_pa(ambient_db) * amb
    x = x + acoustics.spl_to_rms_pa(float(rng.uniform(35, 40))) * rng.standard_normal(n)
    if rng.uniform() < 0.3:
        f = float(rng.choice([300.0, 600.0, 900.0]))
        t = np.arange(n) / sample_rate_hz
        x = x + acoustics.spl_to_rms_pa(float(rng.uniform(50, 65))) * math.sqrt(2) * np.sin(2 * np.pi * f * t + rng.uniform(0, 6.3))
    if rng.uniform() < 0.2:
        sp = acoustics.speech_like(float(rng.uniform(55, 65)), sample_rate_hz=sample_rate_hz, n_samples=n, rng=rng)
        x = x + sp / float(rng.uniform(1.5, 4.0))
    return x


def other_drones(known: Sequence, rng: np.random.Generator, n: int, *, margin: float = 0.2,
                 bpf_hz: tuple[float, float] = (80.0, 3500.0)) -> list:
    """``n`` made-up drone profiles unlike every ``known`` one ("outlier exposure",
    Hendrycks et al. 2019), rendered as the _background class so that the model learns to
    answer "unknown" for a drone it does not know rather than the nearest known name.

    Each copies a random known profile and redraws what sets its sound: the frame (quad,
    hex, octo, y6), the blade count (2-4), the harmonic levels (+-4 dB each), the shaft
    line, broadband level and rpm jitter, and the hover BPF, log-uniform in ``bpf_hz`` but
    more than ``margin`` (relative) away from every known hover BPF. Built from the known
    profiles only: a profile held out of training is never looked at.
    """
    from dataclasses import replace

    from aim_mav.config import ROTORS_PER_FRAME, DroneSound

    hovers = np.array([p.hover_bpf_hz for p in known])
    out = []
    while len(out) < n:
        f = float(np.exp(rng.uniform(np.log(bpf_hz[0]), np.log(bpf_hz[1]))))
        if np.any(np.abs(f / hovers - 1.0) < margin):
            continue
        base = known[int(rng.integers(len(known)))]
        frame = str(rng.choice(list(ROTORS_PER_FRAME)))
        h = np.array(base.sound.harmonics_db, float) + rng.uniform(-4, 4, len(base.sound.harmonics_db))
        h[0] = 0.0
        sound = DroneSound(harmonics_db=tuple(np.minimum(h, 0.0)), shaft_line_db=float(rng.uniform(-20, -6)),
                           broadband_db=float(rng.uniform(-8, -2)), rpm_jitter=float(rng.uniform(0.002, 0.01)))
        scale = f / base.hover_bpf_hz
        out.append(replace(base, name=f"other_{len(out)}", frame=frame, n_rotors=ROTORS_PER_FRAME[frame],
                           n_blades=int(rng.integers(2, 5)), hover_bpf_hz=f,
                           bpf_range_hz=(base.bpf_range_hz[0] * scale, base.bpf_range_hz[1] * scale), sound=sound))
    return out


def sim_clips(profiles: Sequence, seeds: Sequence[int], *, duration_s: float, spec: FeatureSpec, tag: str,
              label: str | None = None) -> list[Clip]:
    """One render per (profile, seed), labelled with the profile name (or ``label``)."""
    out = []
    for p in profiles:
        for s in seeds:
            # one seed stream per (profile, seed): renders differ between profiles and splits
            seed = int(np.random.SeedSequence([s, sum(map(ord, p.name))]).generate_state(1)[0])
            x = render_sim_clip(p, seed, duration_s=duration_s, sample_rate_hz=spec.sample_rate_hz)
            out.append(Clip(label or p.name, f"sim-{tag}/{p.name}/{s}", x, spec.sample_rate_hz))
    return out
