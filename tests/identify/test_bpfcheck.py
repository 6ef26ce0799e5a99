"""The identifier's physics check: the clip's BPF must be one the named drone can fly at."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from aim_mav.config import load_drone
from aim_mav.identify import UNKNOWN, Identifier, ModelError
from aim_mav.identify.bpfcheck import G_M_S2, BpfCheck, clip_bpf

FS = 48000


def rotor_comb(bpf_hz: float, n_blades: int, rng: np.random.Generator, *, duration_s: float = 3.0,
               snr_db: float = 20.0) -> np.ndarray:
    """A rotor-like tone: 8 harmonics of ``bpf_hz`` falling 3 dB each, the shaft line
    ``bpf_hz / n_blades`` at -14 dB, 0.3 % rpm wander, white noise ``snr_db`` below the tones."""
    t = np.arange(int(duration_s * FS)) / FS
    wander = 1.0 + 0.003 * np.sin(2 * np.pi * 0.7 * t + rng.uniform(0, 6.3))
    phase = 2 * np.pi * np.cumsum(bpf_hz * wander) / FS
    x = sum(10 ** (-3 * (k - 1) / 20) * np.sin(k * phase + rng.uniform(0, 6.3)) for k in range(1, 9))
    x = x + 10 ** (-14 / 20) * np.sin(phase / n_blades)
    return x + np.std(x) * 10 ** (-snr_db / 20) * rng.standard_normal(t.size)


def test_flight_band_follows_thrust_and_speed_change() -> None:
    """F_h sqrt(1 - a) (1 - tol) .. F_h ((1 + a)^2 + a^2)^(1/4) (1 + tol), a = dv / (g T)."""
    mini2 = BpfCheck.from_profile(load_drone("dji_mini2"))
    a = 3.0 / (G_M_S2 * 3.0)
    lo, hi = mini2.accepted_hz(3.0)
    assert lo == pytest.approx(328.0 * math.sqrt(1 - a) * 0.97, rel=1e-9)
    assert hi == pytest.approx(328.0 * ((1 + a) ** 2 + a**2) ** 0.25 * 1.03, rel=1e-9)
    assert 300.0 < lo < 303.0 and 354.0 < hi < 357.0
    # longer clips narrow the band towards hover +- tol; short ones are held to bpf_range_hz
    lo10, hi10 = mini2.accepted_hz(10.0)
    assert lo < lo10 < 328.0 * 0.97 * 1.001 and 328.0 * 1.03 * 0.999 < hi10 < hi
    assert mini2.accepted_hz(0.1) == (200.0, 520.0)


@pytest.mark.parametrize("bpf_hz, blades", [(328.0, 2), (605.0, 3), (150.0, 2)])
def test_clip_bpf_finds_a_rotor_comb_in_its_flight_band(bpf_hz, blades, rng) -> None:
    x = rotor_comb(bpf_hz, blades, rng)
    m = clip_bpf(x, FS, search_hz=(0.6 * bpf_hz, 1.6 * bpf_hz), flight_hz=(0.95 * bpf_hz, 1.05 * bpf_hz))
    assert abs(m.bpf_hz - bpf_hz) < 0.005 * bpf_hz
    assert m.strength == pytest.approx(1.0, abs=0.02)


def test_a_7_inch_tone_is_no_mini2_nor_phantom(rng) -> None:
    """288 Hz (a 7-inch quad's hover BPF): within both profiles' bpf_range_hz, but a Mini 2
    (hover 328 Hz) would be falling and a Phantom 4 (193 Hz) climbing hard all clip long."""
    x = rotor_comb(288.0, 2, rng)
    for name in ("dji_mini2", "dji_phantom4"):
        check = BpfCheck.from_profile(load_drone(name))
        lo, hi = check.bpf_range_hz
        assert lo < 288.0 < hi
        m = check.measure(x, FS)
        assert not check.passes(m), m
        assert not m.strength > 0.4, m        # only partial aliases of the 288 Hz comb inside
    mini2 = BpfCheck.from_profile(load_drone("dji_mini2"))
    m = mini2.measure(rotor_comb(335.0, 2, rng), FS)
    assert mini2.passes(m) and abs(m.bpf_hz - 335.0) < 2.0


def test_own_comb_beside_a_loud_interferer_tone_passes(rng) -> None:
    """A quiet Crazyflie (700 Hz) with a 600 Hz line 20 dB above its fundamental."""
    x = rotor_comb(700.0, 2, rng)
    t = np.arange(x.size) / FS
    x = x + 10.0 * np.sin(2 * np.pi * 600.0 * t)
    check = BpfCheck.from_profile(load_drone("crazyflie21"))
    m = check.measure(x, FS)
    assert check.passes(m) and abs(m.bpf_hz - 700.0) < 3.0


def test_noise_has_no_rotor_tone(rng) -> None:
    check = BpfCheck.from_profile(load_drone("dji_mini2"))
    m = check.measure(rng.standard_normal(3 * FS), FS)
    assert not check.passes(m)


def test_round_trip_and_bad_values() -> None:
    c = BpfCheck.from_profile(load_drone("generic_5inch"))
    assert BpfCheck.from_dict(json.loads(json.dumps(c.to_dict()))) == c
    with pytest.raises(ValueError, match="out of range"):
        BpfCheck.from_dict({**c.to_dict(), "hover_bpf_hz": 2000.0})


# -- in the identifier ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def mini2_render():
    pytest.importorskip("aim_mav.sim")
    from aim_mav.identify import FeatureSpec
    from aim_mav.identify.simdata import sim_clips

    return sim_clips([load_drone("dji_mini2")], [71000], duration_s=3.0, spec=FeatureSpec(), tag="bpfcheck")[0]


def _with_checks(model_copy, checks: dict) -> Identifier:
    meta_path = model_copy.with_suffix(".json")
    meta = json.loads(meta_path.read_text())
    meta["bpf_check"] = checks
    meta_path.write_text(json.dumps(meta))
    return Identifier.load(model_copy)


def test_identifier_applies_the_check_of_the_named_class(model_copy, mini2_render) -> None:
    ident = Identifier.load(model_copy)
    if "dji_mini2" not in ident.classes:
        pytest.skip("needs the shipped model (it names dji_mini2)")
    good = BpfCheck.from_profile(load_drone("dji_mini2")).to_dict()
    r = _with_checks(model_copy, {"dji_mini2": good}).identify(mini2_render.audio, FS)
    assert r.name == "dji_mini2" and abs(r.bpf_hz - 328.0) < 0.02 * 328.0, r
    assert r.bpf_accepted_hz[0] < r.bpf_hz < r.bpf_accepted_hz[1]
    # the same clip, but the profile says the drone hovers at 250 Hz: it cannot make 328 Hz
    wrong = {**good, "hover_bpf_hz": 250.0}
    ident = _with_checks(model_copy, {"dji_mini2": wrong})
    r = ident.identify(mini2_render.audio, FS)
    assert r.name == UNKNOWN and r.best_match == "dji_mini2" and r.bpf_accepted_hz[1] < 300.0, r
    d = json.loads(json.dumps(r.to_dict()))
    assert d["bpf_accepted_hz"] == pytest.approx(list(r.bpf_accepted_hz), abs=1e-3)
    per = ident.identify_windows(mini2_render.audio, FS)
    assert per and all(a.name == UNKNOWN for a in per if a.best_match == "dji_mini2")


def test_bad_bpf_check_metadata(model_copy) -> None:
    ident = Identifier.load(model_copy)
    good = BpfCheck.from_profile(load_drone("dji_mini2")).to_dict()
    with pytest.raises(ModelError, match="not classes of the model"):
        _with_checks(model_copy, {"no_such_class": good})
    with pytest.raises(ModelError, match="incomplete or malformed metadata"):
        _with_checks(model_copy, {ident.classes[-1]: {k: v for k, v in good.items() if k != "min_strength"}})
    with pytest.raises(ModelError, match="out of range"):
        _with_checks(model_copy, {ident.classes[-1]: {**good, "min_strength": 0.0}})
