"""Drone dynamics from the sound of its rotors: eqs. 1, 3 and 4 as corrected in DESIGN.md.

Notation: m mass, g gravity, F_i the BPF of rotor i, n blades, S = sum_i F_i^2,
S_h = sum_i F_hover^2. Thrust T = (k_T / n^2) S (the profile's ``thrust_constant`` is
k_T / n^2 in N/Hz^2). In a detected hover T = m g, so S_h, and with it k_T, calibrates
itself online (:class:`ThrustCalibration`).

* Vertical (eq. 4, corrected): ``a_z = g (S / S_h - 1) - (lambda_v / m) v_z |v_z|`` -- no
  mass and no thrust constant needed once S_h is known.
* Horizontal (eq. 3, corrected; the paper swaps sin and cos): vertical balance
  ``T cos(gamma) = m g`` gives ``cos(gamma) = S_h / S`` and
  ``a_h = g tan(gamma) - (lambda_h / m) v_h^2``; steady speed ``v_h = sqrt(m g tan(gamma) / lambda_h)``.
* Yaw (eq. 1): ``I beta = (k_Q / n^2) (sum_A F^2 - sum_B F^2)`` with
  ``k_Q = torque_to_thrust_m * k_T``; which peak family is pair A is unknown from sound,
  so only ``|beta|`` is observed.

Observability, honestly: a_z is strongly observed (1 m/s^2 moves the BPF by ~5 %), but the
tilt of horizontal flight is not: cos(gamma) differs from 1 by gamma^2 / 2, so 1 m/s^2 of
horizontal acceleration moves the BPF by ~0.25 % and steady cruise at 2 m/s (tilt ~0.5 deg
for a 249 g drone) by ~1e-5, far below any BPF estimate's noise. Horizontal speed from
sound alone is therefore weak; the tracker gets it from bearings and height instead.

How S is formed from a :class:`~aim_mav.records.BpfEstimate`: with k peak families the
rotors are assumed split evenly (n_rotors / k per family: exact for quad/hex/octo pairs,
an approximation for Y6), ``S = (n_rotors / k) sum_j peak_j^2``; with no peaks,
``S = n_rotors bpf_hz^2``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aim_mav.config import DroneProfile
from aim_mav.records import BpfEstimate

__all__ = [
    "G_M_S2",
    "sum_f2_hz2",
    "family_split",
    "ThrustCalibration",
    "vertical_accel_m_s2",
    "tilt_rad",
    "horizontal_accel_m_s2",
    "steady_speed_m_s",
    "yaw_accel_rad_s2",
    "SpeedIntegrator",
    "YawIntegrator",
]

G_M_S2 = 9.80665


def sum_f2_hz2(bpf: BpfEstimate | None, n_rotors: int) -> float:
    """S = sum_i F_i^2 in Hz^2 from a BPF estimate (see the module docstring); nan if none."""
    if bpf is None:
        return float("nan")
    peaks = np.asarray([p for p in bpf.peaks_hz if np.isfinite(p) and p > 0], dtype=float)
    if peaks.size:
        return float(n_rotors / peaks.size * (peaks**2).sum())
    if np.isfinite(bpf.bpf_hz) and bpf.bpf_hz > 0:
        return float(n_rotors * bpf.bpf_hz**2)
    return float("nan")


def family_split(bpf: BpfEstimate | None) -> float | None:
    """(max - min) / mean of the BPF families' fundamentals (the rotor split, relative);
    None with fewer than two families."""
    if bpf is None:
        return None
    peaks = [p for p in bpf.peaks_hz if math.isfinite(p) and p > 0]
    if len(peaks) < 2:
        return None
    return (max(peaks) - min(peaks)) / (sum(peaks) / len(peaks))


class ThrustCalibration:
    """Online calibration of S_h = sum F_hover^2 (and so k_T / n^2 = m g / S_h) in hover.

    Starts from the profile (``n_rotors * hover_bpf_hz^2``); each window the caller judges
    to be hover feeds :meth:`add_hover`, a running mean over the last ``window`` hover
    windows. :attr:`calibrated` turns true after ``min_windows`` of them.
    """

    def __init__(self, drone: DroneProfile, *, min_windows: int = 10, window: int = 200) -> None:
        self.drone = drone
        self.min_windows = min_windows
        self._buf = np.zeros(window)
        self._n = 0
        self._i = 0
        self.prior_s_hz2 = float(drone.n_rotors * drone.hover_bpf_hz**2)
        self._median: float | None = None     # median of the buffer, until the next add_hover

    def add_hover(self, s_hz2: float) -> None:
        if not np.isfinite(s_hz2) or s_hz2 <= 0:
            return
        # Reject a hover window far from the current value (a misclassified climb).
        if self._n >= self.min_windows and abs(s_hz2 / self.s_hover_hz2 - 1.0) > 0.02:
            return
        self._buf[self._i] = s_hz2
        self._i = (self._i + 1) % self._buf.size
        self._n = min(self._n + 1, self._buf.size)
        self._median = None

    @property
    def calibrated(self) -> bool:
        return self._n >= self.min_windows

    @property
    def n_windows(self) -> int:
        return self._n

    @property
    def s_hover_hz2(self) -> float:
        if self._n >= self.min_windows:
            # median: robust to the end of a climb or the start of a leg judged "hover"
            # (read several times per window, changed by add_hover only: cached)
            if self._median is None:
                self._median = float(np.median(self._buf[: self._n]))
            return self._median
        return self.prior_s_hz2

    @property
    def thrust_constant(self) -> float:
        """k_T / n^2 in N/Hz^2 such that (k_T / n^2) S_h = m g."""
        return self.drone.mass_kg * G_M_S2 / self.s_hover_hz2


def vertical_accel_m_s2(s_hz2: float, s_hover_hz2: float, vz_m_s: float, drone: DroneProfile) -> float:
    """Eq. 4 corrected: a_z = g (S / S_h - 1) - (lambda_v / m) v_z |v_z| (m/s^2, up positive)."""
    return G_M_S2 * (s_hz2 / s_hover_hz2 - 1.0) - drone.drag_v_n_s2_m2 / drone.mass_kg * vz_m_s * abs(vz_m_s)


def tilt_rad(s_hz2: float, s_hover_hz2: float) -> float:
    """Eq. 3 corrected: cos(gamma) = S_h / S (0 when S <= S_h, i.e. no tilt needed)."""
    if not (np.isfinite(s_hz2) and s_hz2 > 0):
        return float("nan")
    return float(math.acos(min(1.0, s_hover_hz2 / s_hz2)))


def horizontal_accel_m_s2(s_hz2: float, s_hover_hz2: float, vh_m_s: float, drone: DroneProfile) -> float:
    """Eq. 3 corrected: a_h = g tan(gamma) - (lambda_h / m) v_h^2 along the tilt (m/s^2)."""
    gamma = tilt_rad(s_hz2, s_hover_hz2)
    return G_M_S2 * math.tan(gamma) - drone.drag_h_n_s2_m2 / drone.mass_kg * vh_m_s**2


def steady_speed_m_s(gamma_rad: float, drone: DroneProfile) -> float:
    """Drag balance of eq. 3 (a_h = 0): v_h = sqrt(m g tan(gamma) / lambda_h)."""
    return math.sqrt(max(0.0, drone.mass_kg * G_M_S2 * math.tan(gamma_rad) / drone.drag_h_n_s2_m2))


def yaw_accel_rad_s2(bpf: BpfEstimate | None, drone: DroneProfile, thrust_constant: float) -> float:
    """|beta| from eq. 1: (k_Q/n^2) (n/2) |F_hi^2 - F_lo^2| / I, k_Q/n^2 = torque_to_thrust * k_T/n^2.

    Uses the lowest and highest peak families; 0 with fewer than two peaks. The sign (which
    family is pair A) is not observable from sound.
    """
    if bpf is None or len(bpf.peaks_hz) < 2:
        return 0.0
    lo, hi = float(bpf.peaks_hz[0]), float(bpf.peaks_hz[-1])
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return 0.0
    kq = drone.torque_to_thrust_m * thrust_constant
    return kq * (drone.n_rotors / 2.0) * abs(hi**2 - lo**2) / drone.inertia_zz_kg_m2


@dataclass
class _Phase:
    sign: float = 1.0
    seen_drive: bool = False
    quiet_s: float = 0.0


class SpeedIntegrator:
    """Horizontal speed from sound by integrating eq. 3: dv/dt = s g tan(gamma) - (lambda_h/m) v^2.

    The sign s of the tilt relative to the velocity is not observable; a basic horizontal
    motion accelerates, cruises and brakes, so s = +1 until the tilt has once dropped below
    ``cruise_tilt_rad`` for ``cruise_s`` (cruise reached), then -1 (braking). In cruise the
    tilt that balances drag (~0.5 deg at 2 m/s for a 249 g drone) is below what sound
    resolves, so the speed is held rather than decayed by drag. ``reset()`` in hover. The result is weak (see the module docstring): the paper's mode uses it for
    eq. 5; the default filter does not rely on it.
    """

    def __init__(self, drone: DroneProfile, *, cruise_tilt_rad: float = math.radians(2.0), cruise_s: float = 0.3,
                 max_speed_m_s: float = 10.0) -> None:
        self.drone = drone
        self.cruise_tilt_rad = cruise_tilt_rad
        self.cruise_s = cruise_s
        self.max_speed_m_s = max_speed_m_s
        self.reset()

    def reset(self) -> None:
        self.speed_m_s = 0.0
        self.accel_m_s2 = 0.0
        self._ph = _Phase()

    def step(self, gamma_rad: float, dt_s: float) -> float:
        if not np.isfinite(gamma_rad) or dt_s <= 0:
            return self.speed_m_s
        ph = self._ph
        if gamma_rad >= self.cruise_tilt_rad:
            if ph.quiet_s >= self.cruise_s and ph.seen_drive:
                ph.sign = -1.0
            ph.seen_drive = True
            ph.quiet_s = 0.0
        else:
            ph.quiet_s += dt_s
        k = self.drone.drag_h_n_s2_m2 / self.drone.mass_kg
        if gamma_rad < self.cruise_tilt_rad and ph.seen_drive:
            # cruise: the tilt that balances drag is below what sound resolves; hold the speed
            self.accel_m_s2 = 0.0
            return self.speed_m_s
        a = ph.sign * G_M_S2 * math.tan(gamma_rad) - k * self.speed_m_s**2
        self.accel_m_s2 = a
        self.speed_m_s = float(np.clip(self.speed_m_s + a * dt_s, 0.0, self.max_speed_m_s))
        return self.speed_m_s


class YawIntegrator:
    """Yaw angle magnitude from eq. 1: |dpsi| = integral of integral of s |beta|.

    As for speed, the sign of beta relative to the yaw rate is unknown: a yaw manoeuvre
    spins up, then brakes, and the two peak families swap (merge for a window) in between;
    s = +1 until the split first collapses (fewer than two peaks or split below
    ``merge_hz``), then -1. The rate is clamped at >= 0. The direction of the turn (sign of
    dpsi) stays ambiguous: that is what the paper's cached hypotheses are for.
    """

    def __init__(self, *, merge_hz: float = 2.0) -> None:
        self.merge_hz = merge_hz
        self.reset()

    def reset(self) -> None:
        self.rate_rad_s = 0.0
        self.angle_rad = 0.0
        self._sign = 1.0
        self._driving = False

    def step(self, beta_abs_rad_s2: float, split_hz: float, dt_s: float) -> float:
        if dt_s <= 0:
            return self.angle_rad
        if split_hz < self.merge_hz or beta_abs_rad_s2 <= 0:
            if self._driving:
                self._sign = -1.0
            beta = 0.0
        else:
            self._driving = True
            beta = self._sign * beta_abs_rad_s2
        new_rate = max(0.0, self.rate_rad_s + beta * dt_s)
        self.angle_rad += 0.5 * (self.rate_rad_s + new_rate) * dt_s
        self.rate_rad_s = new_rate
        return self.angle_rad
