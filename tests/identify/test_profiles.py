"""The drone profile database (params/drones): every profile loads cleanly and says where
its figures come from."""

from __future__ import annotations

import warnings

import pytest

from aim_mav.config import ROTORS_PER_FRAME, load_drone, params_dir

REQUIRED = {
    "dji_mini2": "quad", "dji_mavic2": "quad", "dji_phantom4": "quad", "dji_spark": "quad",
    "crazyflie21": "quad", "generic_5inch": "quad", "generic_hexacopter": "hex",
    "generic_octocopter": "octo", "generic_y6": "y6",
}
FIGURES = ("mass_kg", "hover_bpf_hz", "bpf_range_hz", "spl_1m_db", "arm_m", "drag_h_n_s2_m2",
           "drag_v_n_s2_m2", "inertia_zz_kg_m2", "torque_to_thrust_m", "max_thrust_to_weight")


def _files():
    return sorted((params_dir() / "drones").glob("*.yaml"))


def test_required_profiles_present_with_their_frames() -> None:
    found = {f.stem: load_drone(f.stem).frame for f in _files()}
    for name, frame in REQUIRED.items():
        assert found.get(name) == frame, name


@pytest.mark.parametrize("path", _files(), ids=lambda p: p.stem)
def test_profile_loads_without_warnings_and_is_consistent(path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        p = load_drone(path.stem)
    assert p.name == path.stem
    assert p.n_rotors == ROTORS_PER_FRAME[p.frame]
    lo, hi = p.bpf_range_hz
    assert lo < p.hover_bpf_hz < hi
    # the BPF search band must leave room for manoeuvres (+-20 % about hover at least)
    assert lo <= 0.8 * p.hover_bpf_hz and hi >= 1.2 * p.hover_bpf_hz


@pytest.mark.parametrize("path", _files(), ids=lambda p: p.stem)
def test_every_figure_has_a_source_or_is_marked_an_estimate(path) -> None:
    """Each figure's line, or the comment block just above it, names a source or 'estimate'."""
    lines = path.read_text(encoding="utf-8").splitlines()
    for key in FIGURES + ("blades",):
        i = next(k for k, line in enumerate(lines) if line.startswith(f"{key}:"))
        j = i
        block = [lines[i]]
        while j > 0 and lines[j - 1].lstrip().startswith("#"):
            j -= 1
            block.append(lines[j])
        text = " ".join(block).lower()
        assert "#" in text, f"{path.name}: {key} has no comment"
        assert any(w in text for w in ("estimate", "specification", "paper", "foerster", "shared/data")), (
            f"{path.name}: {key} names no source and is not marked an estimate"
        )


def _ident(name: str):
    from aim_mav.identify import Identification

    return Identification(name=name, confidence=0.9, best_match=name, distance=1.0, distance_threshold=5.0, n_windows=1)


def test_profile_for_known_and_unknown() -> None:
    from aim_mav.errors import ConfigError
    from aim_mav.identify import UNKNOWN, profile_for

    assert profile_for(_ident("dji_mini2")).hover_bpf_hz == 328.0
    assert profile_for(_ident(UNKNOWN)) is None
    with pytest.raises(ConfigError, match="unknown drone 'my_racer'.*known: .*dji_mini2"):
        profile_for(_ident("my_racer"))
