"""The acoustic flight simulator: scenarios -> recordings with ground truth.

Building blocks, usable on their own (the drone identifier renders rotor sound of many
profiles; front-end benchmarks render static sources):

* :func:`load_scenario` -> :class:`Scenario`; :func:`render` (files) and
  :func:`render_audio` (in memory).
* :func:`fly` (plan of :class:`Segment` + profile -> :class:`FlightState` with per-rotor
  BPFs), :func:`rotor_layout` / :func:`mix` (frames and mixer).
* :func:`rotor_sound`, :func:`tone`, :func:`band_noise`, :func:`speech_like`,
  :func:`diffuse_noise`, :func:`self_noise` (sources, pascal at 1 m).
* :func:`propagate` with :class:`Trajectory` (moving source, image sources, obstacles
  with Maekawa diffraction, air absorption), :func:`maekawa_db`, :func:`leg_detour`.

Example: one mono clip of a profile's rotor sound at 1 m while it flies forward::

    st = fly([Segment("horizontal", delta_m=(6, 0, 0), speed_m_s=2.0)], profile,
             start_m=(0, 0, 1.5), rng=rng)
    p_pa = rotor_sound(st.t_s, st.rotor_bpf_hz, profile, sample_rate_hz=48000,
                       t0_s=0.0, n_samples=int(st.duration_s * 48000), rng=rng)

and a static source heard by every array of a site (room, obstacles):
``render_source(p_pa, (x, y, z), load_site("paper_lab_plos"), sample_rate_hz=48000,
n_samples=...)`` (or :func:`propagate` for bare microphone positions).

``sim`` never imports ``frontend``, ``tracking`` or ``mavlink``.
"""

from aim_mav.sim.acoustics import (
    band_noise,
    bpf_from_rpm,
    diffuse_noise,
    rms_to_spl_db,
    rotor_sound,
    self_noise,
    speech_like,
    spl_to_rms_pa,
    tone,
)
from aim_mav.sim.flight import FlightParams, FlightState, Segment, fly, plan_duration_s
from aim_mav.sim.frames import RotorLayout, mix, rotor_layout
from aim_mav.sim.propagation import Trajectory, leg_detour, maekawa_db, propagate
from aim_mav.sim.render import RenderResult, check_geometry, render, render_audio, render_source
from aim_mav.sim.scenario import Interferer, NoiseSpec, Scenario, load_scenario

__all__ = [
    "Scenario",
    "NoiseSpec",
    "Interferer",
    "load_scenario",
    "render",
    "render_audio",
    "render_source",
    "check_geometry",
    "RenderResult",
    "Segment",
    "FlightParams",
    "FlightState",
    "fly",
    "plan_duration_s",
    "RotorLayout",
    "rotor_layout",
    "mix",
    "rotor_sound",
    "bpf_from_rpm",
    "tone",
    "band_noise",
    "speech_like",
    "diffuse_noise",
    "self_noise",
    "spl_to_rms_pa",
    "rms_to_spl_db",
    "Trajectory",
    "propagate",
    "maekawa_db",
    "leg_detour",
]
