"""Config loaders: valid files load into typed objects; bad ones fail naming file and key."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from aim_mav.config import (
    load_drone,
    load_geometry,
    load_manifest,
    rotation_matrix,
    speed_of_sound_m_s,
)
from aim_mav.errors import AimWarning, ConfigError


def test_shipped_geometries_match_design() -> None:
    g6 = load_geometry("respeaker_6mic")
    assert g6.n_mics == 6 and g6.device_channels == 8 and g6.channels == (0, 1, 2, 3, 4, 5)
    radii = np.hypot(g6.mics_m[:, 0], g6.mics_m[:, 1])
    assert np.allclose(radii, 0.0463, atol=1e-5)
    az = np.degrees(np.arctan2(g6.mics_m[:, 1], g6.mics_m[:, 0])) % 360
    assert np.allclose(az, [120, 180, 240, 300, 0, 60], atol=0.01)
    assert abs(g6.aperture_m - 0.0926) < 1e-4
    g4 = load_geometry("respeaker_4mic")
    assert g4.n_mics == 4 and g4.is_planar
    usb = load_geometry("respeaker_usb_v2")
    assert usb.channels == (1, 2, 3, 4) and usb.device_channels == 6


def test_mini2_profile_and_thrust_constant() -> None:
    p = load_drone("dji_mini2")
    assert p.frame == "quad" and p.n_rotors == 4 and p.n_blades == 2
    assert abs(p.hover_bpf_hz - 328.0) < 1e-9 and abs(p.spl_1m_db - 77.0) < 1e-9
    # sum_i (k_T/n^2) F_hover^2 = m g
    assert abs(p.n_rotors * p.thrust_constant * p.hover_bpf_hz**2 - p.mass_kg * 9.80665) < 1e-9


def test_speed_of_sound_and_rotation() -> None:
    assert abs(speed_of_sound_m_s(20.0) - 343.2) < 0.1
    r = rotation_matrix(90.0)
    assert np.allclose(r @ [1, 0, 0], [0, 1, 0], atol=1e-12)  # array x-axis points north
    assert np.allclose(r @ r.T, np.eye(3))


def _manifest(tmp_path, body: str):
    p = tmp_path / "manifest.yaml"
    p.write_text(body)
    return p


GOOD = """\
sample_rate_hz: 48000
temperature_c: 20.0
drone: dji_mini2
takeoff_m: [2.0, 2.0, 0.0]
units: pascal
arrays:
  - id: a1
    geometry: respeaker_6mic
    position_m: [0.0, 0.0, 0.0]
    yaw_deg: 30.0
    wav: a1.wav
    channels: [0, 1, 2, 3, 4, 5]
"""


def test_manifest_loads(tmp_path) -> None:
    m = load_manifest(_manifest(tmp_path, GOOD))
    assert m.sample_rate_hz == 48000 and m.units == "pascal"
    assert math.isclose(m.speed_of_sound_m_s, speed_of_sound_m_s(20.0))
    a = m.array("a1")
    assert a.wav_path == tmp_path / "a1.wav" and a.placement.yaw_deg == 30.0
    assert m.drone is not None and m.drone.name == "dji_mini2"
    assert m.takeoff_m == (2.0, 2.0, 0.0)


def test_manifest_unknown_key_warns_and_loads(tmp_path) -> None:
    with pytest.warns(AimWarning, match=r"unknown key 'recorder_version'"):
        m = load_manifest(_manifest(tmp_path, GOOD + "recorder_version: 3\n"))
    assert m.sample_rate_hz == 48000


def test_manifest_geometry_by_path(tmp_path) -> None:
    (tmp_path / "geometry_a1.yaml").write_text("name: pair\nmics_m: [[-0.05, 0, 0], [0.05, 0, 0]]\n")
    body = GOOD.replace("geometry: respeaker_6mic", "geometry: geometry_a1.yaml").replace(
        "channels: [0, 1, 2, 3, 4, 5]", "channels: [0, 1]"
    )
    m = load_manifest(_manifest(tmp_path, body))
    assert m.arrays[0].placement.geometry.n_mics == 2


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda s: s.replace("sample_rate_hz: 48000\n", ""), r"manifest.yaml: missing key 'sample_rate_hz'"),
        (lambda s: s.replace("48000", "'fast'"), r"sample_rate_hz: expected an integer, got 'fast'"),
        (lambda s: s.replace("[0.0, 0.0, 0.0]", "[0.0, 0.0]"), r"arrays\[0\]\.position_m: expected a list of 3 numbers"),
        (lambda s: s.replace("respeaker_6mic", "respeaker_99mic"), r"unknown array 'respeaker_99mic' \(known: .*respeaker_6mic"),
        (lambda s: s.replace("dji_mini2", "dji_nonesuch"), r"drone: unknown drone 'dji_nonesuch'"),
        (lambda s: s.replace("[0, 1, 2, 3, 4, 5]", "[0, 1, 2]"), r"channels: expected 6 channel numbers"),
        (lambda s: s.replace("units: pascal", "units: volts"), r"units: expected one of pascal\|full_scale, got 'volts'"),
        (lambda s: s + "  - id: a1\n    geometry: respeaker_4mic\n    position_m: [1, 1, 0]\n    wav: b.wav\n", r"distinct array ids"),
        (lambda s: "arrays: [\n", r"not valid YAML"),
    ],
)
def test_manifest_errors_name_the_key(tmp_path, edit, message) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AimWarning)
        with pytest.raises(ConfigError, match=message):
            load_manifest(_manifest(tmp_path, edit(GOOD)))


def test_missing_manifest_is_config_error(tmp_path) -> None:
    with pytest.raises(ConfigError, match=r"no such file"):
        load_manifest(tmp_path / "absent.yaml")
