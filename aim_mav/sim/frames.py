"""Rotor layouts of the four frames and the mixer that turns wrench into rotor thrusts.

Body frame: x forward, y left, z up (FLU). Rotor numbering follows the paper's Sec. 3.2
pairings so that the groups the paper lists fall out of the geometry:

* quad (X): 1 front-left, 2 front-right, 3 rear-right, 4 rear-left. Pitching splits
  (f1 f2)(f3 f4); yawing splits (f1 f3)(f2 f4).
* hex: 1 at +30 deg, then clockwise every 60 deg. Pitch groups (f1 f2)(f3 f6)(f4 f5).
* octo: 1 at +22.5 deg, then clockwise every 45 deg. Pitch groups (f1 f2)(f3 f8)(f4 f7)(f5 f6).
* y6: coaxial pairs, 1/2 on the rear arm (180 deg), 3/4 front-left (+60 deg), 5/6
  front-right (-60 deg); odd rotors on top. Pitch groups (f3 f4 f5 f6)(f1 f2).

Spin ``s_i = +1`` is counter-clockwise seen from above; its reaction torque on the body is
``-s_i * kappa * T_i`` about +z with ``kappa = torque_to_thrust_m`` (k_Q / k_T).

Mixer: ``[T, tau_x, tau_y, tau_z]^T = B @ T_i`` with rows ``1``, ``y_i``, ``-x_i`` and
``-s_i kappa`` (r x F for a thrust T_i along +z at (x_i, y_i)); the rotor thrusts are the
least-norm solution ``T_i = pinv(B) @ wrench``, clipped to [0, T_max].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["RotorLayout", "rotor_layout", "mix"]


@dataclass(frozen=True, eq=False)
class RotorLayout:
    """Rotor positions ``xy_m`` [shape=(n, 2)] in the body frame and spins ``spin`` [shape=(n,)]."""

    frame: str
    xy_m: np.ndarray
    spin: np.ndarray
    torque_to_thrust_m: float

    @property
    def n_rotors(self) -> int:
        return int(self.spin.shape[0])

    @property
    def allocation(self) -> np.ndarray:
        """B [shape=(4, n)]: wrench (T, tau_x, tau_y, tau_z) = B @ rotor thrusts."""
        x, y = self.xy_m[:, 0], self.xy_m[:, 1]
        return np.stack([np.ones_like(x), y, -x, -self.spin * self.torque_to_thrust_m])


def rotor_layout(frame: str, arm_m: float, torque_to_thrust_m: float) -> RotorLayout:
    """The rotor geometry of ``frame`` (quad|hex|octo|y6) with arms of ``arm_m``."""
    if frame == "quad":
        ang = np.radians([45.0, -45.0, -135.0, 135.0])
        spin = np.array([1.0, -1.0, 1.0, -1.0])
    elif frame == "hex":
        ang = np.radians(30.0 - 60.0 * np.arange(6))
        spin = np.array([1.0, -1.0] * 3)
    elif frame == "octo":
        ang = np.radians(22.5 - 45.0 * np.arange(8))
        spin = np.array([1.0, -1.0] * 4)
    elif frame == "y6":
        ang = np.radians([180.0, 180.0, 60.0, 60.0, -60.0, -60.0])
        spin = np.array([1.0, -1.0] * 3)
    else:
        raise ValueError(f"{frame=} must be one of quad|hex|octo|y6")
    xy = arm_m * np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    return RotorLayout(frame, xy, spin, float(torque_to_thrust_m))


def mix(layout: RotorLayout, wrench: np.ndarray, *, max_thrust_n: float) -> np.ndarray:
    """Rotor thrusts [shape=(n_rotors, n_t)] for wrench [shape=(4, n_t)] = (T, tau_x, tau_y, tau_z).

    Least-norm allocation ``pinv(B) @ wrench``, clipped to [0, max_thrust_n] per rotor.
    """
    thrust = np.linalg.pinv(layout.allocation) @ np.asarray(wrench, dtype=float)
    return np.clip(thrust, 0.0, max_thrust_n)
