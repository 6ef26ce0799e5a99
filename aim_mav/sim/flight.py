"""Flight model: a plan of basic motions -> smooth trajectory -> forces -> rotor BPFs.

The plan is a list of :class:`Segment` (hover, vertical, horizontal, yaw, and the combined
``move``: a straight 3-D leg with an optional simultaneous yaw). Each segment's path
coordinate accelerates with ``a = A sin^2(pi t / t_a)`` (continuous jerk) for
``t_a = 2 V / a_max``, cruises at V and decelerates symmetrically.

From the trajectory the model computes, per control step (inverse dynamics):

* thrust vector ``T b_z = m (a + g z) + lambda_h v_h |v_h| + lambda_v v_z |v_z| z``
  (drag opposes motion, DroneProfile's lambda_h, lambda_v; the paper's eqs. 3-4);
* tilt (roll, pitch) in the yaw frame from ``b_z``; body torques
  ``tau_x = I_xx phi'', tau_y = I_yy theta''`` with ``I_xx = I_yy = I_zz / 2`` (flat frame,
  an estimate) and ``tau_z = I_zz psi'' + c_yaw kappa m g psi'|psi'|`` (rotational drag, so a
  steady yaw rate keeps the rotor pairs split as Fig. 7 shows);
* an aerodynamic nose-up pitch moment in forward flight,
  ``M = c_pitch m g arm |v_h|^2 / (1 m/s)^2`` about ``-(z x v_h)``: the rear rotors fly in
  the front rotors' wake and must lift more (observed in flight logs of multirotors). The
  mixer cancels it, which gives the STEADY front/back BPF split of Fig. 7c / Fig. 8
  (coefficient ``pitch_moment_coeff``, an estimate: 0.01 splits the BPFs of a DJI Mini 2
  by ~5 % at 2 m/s and ~1.4 % at 1 m/s);
* rotor thrusts through the frame's mixer (:mod:`aim_mav.sim.frames`) and BPFs from
  ``T_i = (k_T / n^2) F_i^2`` with ``k_T / n^2 = DroneProfile.thrust_constant``;
* rpm jitter: each rotor's BPF times ``1 + j_i(t)``, ``j_i`` a first-order low-pass
  (0.2 s) Gaussian process with rms ``profile.sound.rpm_jitter``, seeded.

Hover and vertical motion therefore give one BPF family (all F_i equal; vertical
acceleration raises or lowers them together), yaw and horizontal give two (quad).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from aim_mav.config import DroneProfile
from aim_mav.sim.frames import RotorLayout, mix, rotor_layout

__all__ = ["Segment", "FlightParams", "FlightState", "fly", "plan_duration_s", "G_M_S2"]

G_M_S2 = 9.80665
Motion = Literal["hover", "yaw", "horizontal", "vertical"]


@dataclass(frozen=True)
class Segment:
    """One leg of a flight plan.

    ``kind`` is hover|vertical|horizontal|yaw|move. Hover holds for ``duration_s``.
    Translations go by ``delta_m`` (site frame, metres) at cruise ``speed_m_s``; a yaw
    turns by ``yaw_delta_deg`` at ``yaw_rate_deg_s``; a ``move`` may do both at once (its
    yaw is stretched over the leg's duration). ``motion`` is the basic-motion label written
    to truth.csv: for a combined move the dominant one (any horizontal travel ->
    horizontal, else vertical travel -> vertical, else yaw), which is what Table 1 of the
    paper would see (split peaks and a moving DoA, or one family and a moving DoA).
    """

    kind: str
    duration_s: float = 0.0
    delta_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    speed_m_s: float = 1.0
    yaw_delta_deg: float = 0.0
    yaw_rate_deg_s: float = 45.0

    @property
    def motion(self) -> Motion:
        dx, dy, dz = self.delta_m
        if self.kind == "hover":
            return "hover"
        if math.hypot(dx, dy) > 1e-9:
            return "horizontal"
        if abs(dz) > 1e-9:
            return "vertical"
        if abs(self.yaw_delta_deg) > 1e-9:
            return "yaw"
        return "hover"


@dataclass(frozen=True)
class FlightParams:
    """Knobs of the flight model (estimates; the scenario may override them)."""

    accel_m_s2: float = 1.0            # translational acceleration limit
    yaw_accel_deg_s2: float = 180.0    # yaw acceleration limit
    pitch_moment_coeff: float = 0.01   # M_aero / (m g arm) per (m/s)^2
    yaw_drag_coeff: float = 0.02       # yaw drag / (kappa m g) per (rad/s)^2
    jitter_time_s: float = 0.2         # correlation time of rpm jitter
    control_rate_hz: float = 500.0


@dataclass(frozen=True, eq=False)
class FlightState:
    """The flown trajectory at the control rate.

    ``t_s`` [shape=(n,)]; ``position_m``, ``velocity_m_s``, ``acceleration_m_s2``
    [shape=(n, 3)] site frame ENU; ``yaw_rad`` [shape=(n,)] body x-axis from east, CCW;
    ``tilt_rad`` [shape=(n, 2)] (roll, pitch) in the yaw frame; ``thrust_n`` and
    ``rotor_bpf_hz`` [shape=(n_rotors, n)]; ``motion`` [shape=(n,)] basic-motion labels;
    ``segment`` [shape=(n,)] index of the plan segment flown.
    """

    t_s: np.ndarray
    position_m: np.ndarray
    velocity_m_s: np.ndarray
    acceleration_m_s2: np.ndarray
    yaw_rad: np.ndarray
    tilt_rad: np.ndarray
    thrust_n: np.ndarray
    rotor_bpf_hz: np.ndarray
    motion: np.ndarray
    segment: np.ndarray
    layout: RotorLayout = field(repr=False)
    hover_bpf_hz: float = 0.0

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])

    def position_at(self, t_s: np.ndarray) -> np.ndarray:
        """Linear interpolation of the position [shape=(len(t_s), 3)] (held at the ends)."""
        t = np.asarray(t_s, dtype=float)
        return np.stack([np.interp(t, self.t_s, self.position_m[:, k]) for k in range(3)], axis=-1)


def _profile(length: float, v_max: float, a_max: float) -> tuple[float, float, float]:
    """(cruise speed V, accel time t_a, total time) of the sin^2 profile over ``length``.

    Acceleration ``a(t) = A sin^2(pi t / t_a)`` with ``A = 2 V / t_a`` (peak a_max, so
    ``t_a = 2 V / a_max``): jerk is continuous, so the attitude (tilt ~ acceleration) and
    the torques that drive it (~ its second derivative) stay finite. Distance while
    accelerating: V t_a / 2.
    """
    if length <= 0.0:
        return 0.0, 0.0, 0.0
    v = v_max
    t_a = 2.0 * v / a_max
    if v * t_a > length:  # too short to reach v_max: L = V t_a = 2 V^2 / a
        v = math.sqrt(0.5 * a_max * length)
        t_a = 2.0 * v / a_max
    t_c = (length - v * t_a) / v
    return v, t_a, 2.0 * t_a + t_c


def _s_acc(t: np.ndarray, v: float, t_a: float) -> np.ndarray:
    """Distance covered after t in [0, t_a] of the sin^2 acceleration phase."""
    a = 2.0 * v / t_a
    w = 2.0 * math.pi / t_a
    return a * (0.25 * t * t + (np.cos(w * t) - 1.0) / (2.0 * w * w))


def _path(t: np.ndarray, v: float, t_a: float, total: float) -> np.ndarray:
    """Path coordinate s(t): sin^2 acceleration, cruise at V, mirrored deceleration."""
    if total <= 0.0:
        return np.zeros_like(t)
    t_c = total - 2.0 * t_a
    length = v * t_a + v * t_c
    acc = _s_acc(np.clip(t, 0.0, t_a), v, t_a)
    cru = 0.5 * v * t_a + v * (t - t_a)
    dec = length - _s_acc(np.clip(total - t, 0.0, t_a), v, t_a)
    return np.where(t < t_a, acc, np.where(t < t_a + t_c, cru, dec))


def _segment_time(seg: Segment, p: FlightParams) -> tuple[float, tuple, tuple]:
    length = float(np.linalg.norm(seg.delta_m))
    lin = _profile(length, seg.speed_m_s, p.accel_m_s2)
    ang = _profile(abs(seg.yaw_delta_deg), seg.yaw_rate_deg_s, p.yaw_accel_deg_s2)
    if seg.kind == "hover":
        return seg.duration_s, lin, ang
    total = max(lin[2], ang[2])
    if seg.kind == "move" and lin[2] > 0 and ang[2] > 0 and ang[2] < total:
        # turn while moving: spread the yaw over the whole leg
        ang = _stretch(abs(seg.yaw_delta_deg), total, p.yaw_accel_deg_s2)
    return total, lin, ang


def _stretch(length: float, total: float, a_max: float) -> tuple[float, float, float]:
    """sin^2 profile covering ``length`` in exactly ``total`` with t_a = total / 4."""
    t_a = total / 4.0
    v = length / (total - t_a)
    return v, t_a, total


def plan_duration_s(plan: list[Segment], params: FlightParams = FlightParams()) -> float:
    return float(sum(_segment_time(s, params)[0] for s in plan))


def _low_pass_noise(rng: np.random.Generator, n_ch: int, n: int, dt: float, tau: float, rms: float) -> np.ndarray:
    from scipy.signal import lfilter

    a = math.exp(-dt / tau)
    w = rng.standard_normal((n_ch, n + int(5 * tau / dt)))
    y = lfilter([math.sqrt(1 - a * a)], [1.0, -a], w, axis=-1)[:, -n:]
    return rms * y


def fly(
    plan: list[Segment],
    profile: DroneProfile,
    *,
    start_m: tuple[float, float, float],
    start_yaw_deg: float = 0.0,
    params: FlightParams = FlightParams(),
    rng: np.random.Generator | None = None,
    t_start_s: float = 0.0,
    duration_s: float | None = None,
) -> FlightState:
    """Fly ``plan`` with ``profile`` from ``start_m``; returns the state at the control rate.

    The state covers ``[t_start_s, duration_s]`` (default: the plan's length); before the
    first and after the last segment the drone hovers. ``rng`` drives the rpm jitter
    (none when ``rng`` is None).
    """
    dt = 1.0 / params.control_rate_hz
    total = plan_duration_s(plan, params)
    end = total if duration_s is None else duration_s
    t = np.arange(int(math.floor((end - t_start_s) / dt + 1e-9)) + 1) * dt + t_start_s
    n = t.size
    pos = np.tile(np.asarray(start_m, float), (n, 1))
    yaw = np.full(n, math.radians(start_yaw_deg))
    motion = np.full(n, "hover", dtype=object)
    segment = np.full(n, -1, dtype=int)
    p0 = np.asarray(start_m, float)
    y0 = math.radians(start_yaw_deg)
    t0 = 0.0
    for i, seg in enumerate(plan):
        seg_t, lin, ang = _segment_time(seg, params)
        length = float(np.linalg.norm(seg.delta_m))
        d = np.asarray(seg.delta_m, float)
        m = (t >= t0) & (t < t0 + seg_t) if i < len(plan) - 1 else (t >= t0)
        tl = np.clip(t[m] - t0, 0.0, seg_t)
        if length > 0:
            s = _path(np.minimum(tl, lin[2]), *lin) / (_path(np.array([lin[2]]), *lin)[0])
            pos[m] = p0 + s[:, None] * d
        else:
            pos[m] = p0
        if abs(seg.yaw_delta_deg) > 0:
            s = _path(np.minimum(tl, ang[2]), *ang) / (_path(np.array([ang[2]]), *ang)[0])
            yaw[m] = y0 + s * math.radians(seg.yaw_delta_deg)
        else:
            yaw[m] = y0
        motion[m & (t < t0 + seg_t)] = seg.motion
        segment[m & (t < t0 + seg_t)] = i
        p0 = p0 + d
        y0 = y0 + math.radians(seg.yaw_delta_deg)
        t0 += seg_t
    # times before the plan (t < 0) hold the start; after it, the end (already so).
    pos[t < 0] = np.asarray(start_m, float)
    yaw[t < 0] = math.radians(start_yaw_deg)

    vel = np.gradient(pos, dt, axis=0)
    acc = np.gradient(vel, dt, axis=0)
    yaw_rate = np.gradient(yaw, dt)
    yaw_acc = np.gradient(yaw_rate, dt)

    m_kg, g = profile.mass_kg, G_M_S2
    vh = vel.copy()
    vh[:, 2] = 0.0
    speed_h = np.linalg.norm(vh, axis=1)
    f = m_kg * (acc + np.array([0.0, 0.0, g]))
    f += profile.drag_h_n_s2_m2 * vh * speed_h[:, None]
    f[:, 2] += profile.drag_v_n_s2_m2 * vel[:, 2] * np.abs(vel[:, 2])
    thrust = np.linalg.norm(f, axis=1)
    bz = f / thrust[:, None]
    cy, sy = np.cos(yaw), np.sin(yaw)
    # b_z in the yaw frame (rotate by -yaw)
    bx = cy * bz[:, 0] + sy * bz[:, 1]
    by = -sy * bz[:, 0] + cy * bz[:, 1]
    pitch = np.arctan2(bx, bz[:, 2])
    roll = np.arctan2(-by, np.hypot(bx, bz[:, 2]))
    i_xy = 0.5 * profile.inertia_zz_kg_m2
    tau_x = i_xy * np.gradient(np.gradient(roll, dt), dt)
    tau_y = i_xy * np.gradient(np.gradient(pitch, dt), dt)
    kappa = profile.torque_to_thrust_m
    tau_z = profile.inertia_zz_kg_m2 * yaw_acc + params.yaw_drag_coeff * kappa * m_kg * g * yaw_rate * np.abs(yaw_rate)
    # aerodynamic nose-up moment ~ |v_h|^2 about -(z x v_hat); the mixer supplies its opposite
    m_aero = params.pitch_moment_coeff * m_kg * g * profile.arm_m * speed_h**2
    axis_w = np.stack([vh[:, 1], -vh[:, 0]], axis=-1)  # -(z x v) = (v_y, -v_x, 0)
    norm = np.maximum(speed_h, 1e-12)
    ax_b = (cy * axis_w[:, 0] + sy * axis_w[:, 1]) / norm
    ay_b = (-sy * axis_w[:, 0] + cy * axis_w[:, 1]) / norm
    tau_x = tau_x - m_aero * ax_b
    tau_y = tau_y - m_aero * ay_b

    layout = rotor_layout(profile.frame, profile.arm_m, kappa)
    t_max = profile.max_thrust_to_weight * m_kg * g / layout.n_rotors
    rotor_t = mix(layout, np.stack([thrust, tau_x, tau_y, tau_z]), max_thrust_n=t_max)
    bpf = np.sqrt(rotor_t / profile.thrust_constant)
    if rng is not None and profile.sound.rpm_jitter > 0:
        bpf = bpf * (1.0 + _low_pass_noise(rng, layout.n_rotors, n, dt, params.jitter_time_s, profile.sound.rpm_jitter))
    return FlightState(
        t_s=t, position_m=pos, velocity_m_s=vel, acceleration_m_s2=acc, yaw_rad=yaw,
        tilt_rad=np.stack([roll, pitch], axis=-1), thrust_n=rotor_t, rotor_bpf_hz=bpf,
        motion=motion, segment=segment, layout=layout, hover_bpf_hz=profile.hover_bpf_hz,
    )
