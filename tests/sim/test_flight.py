"""Flight model and mixer: rotor-speed groups of the paper's Sec. 3.2 for each frame."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aim_mav.config import load_drone
from aim_mav.sim import FlightParams, Segment, fly, mix, rotor_layout
from aim_mav.sim.flight import G_M_S2


def groups(values: np.ndarray, tol: float) -> list[set[int]]:
    """Rotors (1-based) grouped by equal value (within tol), sorted by value."""
    order = np.argsort(values)
    out: list[set[int]] = []
    last = None
    for i in order:
        if last is None or values[i] - last > tol:
            out.append(set())
        out[-1].add(int(i) + 1)
        last = values[i]
    return out


PITCH_GROUPS = {  # paper Sec. 3.2, "Horizontal motion", pitching
    "quad": [{1, 2}, {3, 4}],
    "hex": [{1, 2}, {3, 6}, {4, 5}],
    "octo": [{1, 2}, {3, 8}, {4, 7}, {5, 6}],
    "y6": [{3, 4, 5, 6}, {1, 2}],
}


@pytest.mark.parametrize("frame", list(PITCH_GROUPS))
def test_mixer_pitch_and_yaw_groups_follow_the_paper(frame):
    lay = rotor_layout(frame, 0.2, 0.015)
    w = 10.0
    pitch = mix(lay, np.array([[w], [0.0], [0.05], [0.0]]), max_thrust_n=100)[:, 0]
    got = groups(pitch, 1e-6)
    want = PITCH_GROUPS[frame]
    assert sorted(map(sorted, got)) == sorted(map(sorted, want)), got
    yaw = mix(lay, np.array([[w], [0.0], [0.0], [0.01]]), max_thrust_n=100)[:, 0]
    g = groups(yaw, 1e-6)
    assert len(g) == 2 and len(g[0]) == len(g[1])  # f_{2i-1} != f_{2i}: two equal pairs/sets
    # the wrench is reproduced exactly
    for thrust, wrench in ((pitch, [w, 0, 0.05, 0]), (yaw, [w, 0, 0, 0.01])):
        assert lay.allocation @ thrust == pytest.approx(wrench, abs=1e-9)


@pytest.fixture(scope="module")
def mini2():
    return load_drone("dji_mini2")


def test_hover_balances_gravity_at_hover_bpf(mini2):
    st = fly([Segment("hover", duration_s=2.0)], mini2, start_m=(0, 0, 1))
    assert st.thrust_n.sum(axis=0) == pytest.approx(mini2.mass_kg * G_M_S2, rel=1e-9)
    assert st.rotor_bpf_hz == pytest.approx(mini2.hover_bpf_hz, rel=1e-9)


def test_vertical_motion_moves_all_rotors_together_and_obeys_eq4(mini2):
    st = fly([Segment("vertical", delta_m=(0, 0, 3.0), speed_m_s=1.0)], mini2, start_m=(0, 0, 1))
    spread = np.ptp(st.rotor_bpf_hz, axis=0)
    assert spread.max() < 1e-6 * mini2.hover_bpf_hz
    # eq. 4: a_z = g (sum F^2 / sum F_hover^2 - 1) - (lambda_v / m) v_z |v_z|
    f2 = (st.rotor_bpf_hz**2).sum(axis=0) / (mini2.n_rotors * mini2.hover_bpf_hz**2)
    vz = st.velocity_m_s[:, 2]
    az = G_M_S2 * (f2 - 1.0) - mini2.drag_v_n_s2_m2 / mini2.mass_kg * vz * np.abs(vz)
    inner = slice(5, -5)
    assert az[inner] == pytest.approx(st.acceleration_m_s2[inner, 2], abs=1e-6)


def test_steady_forward_flight_keeps_the_front_back_split(mini2):
    st = fly([Segment("horizontal", delta_m=(20.0, 0, 0), speed_m_s=2.0)], mini2, start_m=(0, 0, 1))
    cruise = np.abs(st.velocity_m_s[:, 0] - 2.0) < 1e-6
    cruise &= np.roll(cruise, 25) & np.roll(cruise, -25)  # 50 ms clear of the phase junctions
    assert cruise.sum() > 1000  # several seconds of steady speed, zero acceleration
    front = st.rotor_bpf_hz[[0, 1]][:, cruise].mean()
    rear = st.rotor_bpf_hz[[2, 3]][:, cruise].mean()
    split = (rear - front) / mini2.hover_bpf_hz
    assert 0.03 < split < 0.08, split  # ~5 % at 2 m/s with the default pitch-moment coefficient
    no_moment = fly([Segment("horizontal", delta_m=(20.0, 0, 0), speed_m_s=2.0)], mini2, start_m=(0, 0, 1),
                    params=dataclasses.replace(FlightParams(), pitch_moment_coeff=0.0))
    assert np.ptp(no_moment.rotor_bpf_hz[:, cruise], axis=0).max() < 1e-6 * mini2.hover_bpf_hz
    # eq. 3 with the tilt: cos(gamma) = sum F_hover^2 / sum F^2 at steady speed
    gamma = np.arctan(mini2.drag_h_n_s2_m2 * 4.0 / (mini2.mass_kg * G_M_S2))
    f2 = (st.rotor_bpf_hz[:, cruise] ** 2).sum(axis=0) / (4 * mini2.hover_bpf_hz**2)
    assert 1.0 / f2 == pytest.approx(np.cos(gamma), rel=1e-6)


def test_steady_yaw_splits_the_spin_pairs(mini2):
    st = fly([Segment("yaw", yaw_delta_deg=720.0, yaw_rate_deg_s=90.0)], mini2, start_m=(0, 0, 1))
    steady = np.abs(np.degrees(np.gradient(st.yaw_rad, st.t_s)) - 90.0) < 1e-3
    f = st.rotor_bpf_hz[:, steady]
    assert np.abs(f[0] - f[2]).max() < 1e-6 and np.abs(f[1] - f[3]).max() < 1e-6
    assert (f[1] - f[0]).min() > 0.01 * mini2.hover_bpf_hz  # CW rotors faster: CCW yaw


def test_rpm_jitter_has_the_profile_rms(mini2, rng):
    st = fly([Segment("hover", duration_s=60.0)], mini2, start_m=(0, 0, 1), rng=rng)
    rel = st.rotor_bpf_hz / mini2.hover_bpf_hz - 1.0
    assert np.std(rel) == pytest.approx(mini2.sound.rpm_jitter, rel=0.25)
    assert abs(np.corrcoef(rel[0], rel[1])[0, 1]) < 0.2  # independent per rotor


def test_motion_labels_and_end_state(mini2):
    plan = [Segment("hover", duration_s=1.0), Segment("move", delta_m=(2.0, 0.0, 1.0), speed_m_s=1.0, yaw_delta_deg=90.0),
            Segment("yaw", yaw_delta_deg=-90.0), Segment("vertical", delta_m=(0, 0, -1.0), speed_m_s=0.5)]
    st = fly(plan, mini2, start_m=(1.0, 2.0, 1.0), start_yaw_deg=10.0)
    assert list(dict.fromkeys(st.motion)) == ["hover", "horizontal", "yaw", "vertical"]
    assert st.position_m[-1] == pytest.approx([3.0, 2.0, 1.0], abs=1e-9)
    assert np.degrees(st.yaw_rad[-1]) == pytest.approx(10.0, abs=1e-9)


@pytest.mark.parametrize("frame,n", [("quad", 4), ("hex", 6), ("octo", 8), ("y6", 6)])
def test_every_frame_flies_with_the_paper_groups(mini2, frame, n):
    prof = dataclasses.replace(mini2, frame=frame, n_rotors=n, mass_kg=mini2.mass_kg * n / 4)
    hover = fly([Segment("hover", duration_s=1.0)], prof, start_m=(0, 0, 1))
    assert np.ptp(hover.rotor_bpf_hz) < 1e-6 and hover.rotor_bpf_hz[0, 0] == pytest.approx(prof.hover_bpf_hz)
    st = fly([Segment("horizontal", delta_m=(20.0, 0, 0), speed_m_s=2.0)], prof, start_m=(0, 0, 1))
    cruise = np.abs(st.velocity_m_s[:, 0] - 2.0) < 1e-6
    cruise &= np.roll(cruise, 25) & np.roll(cruise, -25)
    f = st.rotor_bpf_hz[:, cruise].mean(axis=1)
    got = groups(f, 1e-3)
    assert sorted(map(sorted, got)) == sorted(map(sorted, PITCH_GROUPS[frame])), (frame, f)
    assert got[-1] == PITCH_GROUPS[frame][-1]  # the rear rotors are the fastest (they hold the nose down)
