"""Propagation physics: TDoA, 1/r, pyroomacoustics cross-check, obstacles (Maekawa)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import butter, sosfilt

from aim_mav.config import Box, Room, load_drone, load_geometry
from aim_mav.sim import Trajectory, fly, leg_detour, maekawa_db, propagate, rotor_sound, Segment

FS = 48000
C = 343.0


def tdoa_samples(y: np.ndarray, *, fmax_hz: float = 6000.0) -> float:
    """TDoA of channel 0 relative to channel 1 in samples (positive: 0 hears later).

    GCC-PHAT integer peak, then the weighted least-squares slope of the residual cross
    phase (independent of aim_mav's front end).
    """
    n = y.shape[1]
    x = np.fft.rfft(y, axis=-1)
    f = np.fft.rfftfreq(n, 1.0 / FS)
    cs = x[0] * np.conj(x[1])
    w = (f > 100.0) & (f < fmax_hz)
    cc = np.fft.irfft(np.where(w, cs / (np.abs(cs) + 1e-30), 0.0), n)
    k = int(np.argmax(np.concatenate([cc[-300:], cc[:300]]))) - 300
    ph = np.angle(cs * np.exp(2j * np.pi * f * k / FS))
    wt = np.abs(cs) * w
    return k - float(np.sum(wt * f * ph) / np.sum(wt * f * f)) * FS / (2 * np.pi)


def noise(rng, seconds: float, fmax_hz: float = 6000.0) -> np.ndarray:
    return sosfilt(butter(8, fmax_hz, fs=FS, output="sos"), rng.standard_normal(int(seconds * FS)))


@pytest.mark.parametrize("src", [(3.0, 1.3, 0.5), (-2.0, 4.0, 2.5), (0.7, -0.4, 1.0), (6.0, -6.0, 0.1)])
def test_static_tdoa_equals_geometry_within_tenth_of_a_sample(rng, src):
    geom = load_geometry("respeaker_6mic")
    mics = geom.mics_m + np.array([0.0, 0.0, 0.0])
    x = noise(rng, 1.5)
    (y,) = propagate(x, Trajectory.static(src), [mics], sample_rate_hz=FS, n_samples=FS, speed_of_sound_m_s=C,
                     source_t0_s=-0.5)
    s = np.asarray(src)
    for i, j in [(0, 3), (1, 4), (2, 5), (0, 1)]:
        geo = (np.linalg.norm(s - mics[i]) - np.linalg.norm(s - mics[j])) / C * FS
        est = tdoa_samples(y[[i, j]])
        assert abs(est - geo) < 0.1, (i, j, est, geo)


@pytest.fixture(scope="module")
def room_case():
    pra = pytest.importorskip("pyroomacoustics")
    rng = np.random.default_rng(7)
    dims = np.array([6.0, 5.0, 3.0])
    rho = {"west": 0.5, "east": 0.5, "south": 0.5, "north": 0.5, "floor": 0.6, "ceiling": 0.4}
    src = np.array([4.2, 3.1, 1.6])
    mics = np.array([1.5, 1.2, 0.9]) + load_geometry("respeaker_6mic").mics_m
    x = noise(rng, 2.0)
    out = {}
    for order in (0, 1):
        room = Room((0.0, 0.0, 0.0), tuple(dims), rho if order else {k: 0.0 for k in rho})
        (mine,) = propagate(x, Trajectory.static(src), [mics], sample_rate_hz=FS, n_samples=FS, speed_of_sound_m_s=C,
                            source_t0_s=-0.5, room=room, air_absorption=False)
        pra.constants.set("c", C)
        mat = {k: pra.Material(1.0 - (v**2 if order else 0.0)) for k, v in rho.items()}
        pr = pra.ShoeBox(dims, fs=FS, materials=mat, max_order=order, air_absorption=False)
        pr.add_source(src, signal=x[int(0.5 * FS):])
        pr.add_microphone_array(mics.T)
        pr.simulate()
        half = pra.constants.get("frac_delay_length") // 2
        out[order] = (mine, pr.mic_array.signals[:, half: half + FS])
    return src, mics, out


def test_room_render_matches_pyroomacoustics_image_source(room_case):
    src, mics, out = room_case
    mine, ref = out[1]
    for m in range(mics.shape[0]):
        a, b = mine[m, 4000:], ref[m, 4000:FS]
        corr = float(np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b))
        level_db = 20 * np.log10(np.std(a) / np.std(b))
        assert corr > 0.99, (m, corr)
        assert abs(level_db) < 0.2, (m, level_db)
    for i, j in [(0, 3), (1, 4), (2, 5)]:
        assert abs(tdoa_samples(mine[[i, j]]) - tdoa_samples(ref[[i, j]])) < 0.1


def test_free_field_tdoa_matches_geometry_and_pyroomacoustics(room_case):
    src, mics, out = room_case
    mine, ref = out[0]
    for i, j in [(0, 3), (1, 4), (2, 5)]:
        geo = (np.linalg.norm(src - mics[i]) - np.linalg.norm(src - mics[j])) / C * FS
        assert abs(tdoa_samples(mine[[i, j]]) - geo) < 0.1
        assert abs(tdoa_samples(ref[[i, j]]) - geo) < 0.1


def test_spl_follows_inverse_distance_in_free_field(rng):
    drone = load_drone("dji_mini2")
    st = fly([Segment("hover", duration_s=2.0)], drone, start_m=(0.0, 0.0, 1.5), t_start_s=-0.5, rng=rng)
    src = rotor_sound(st.t_s, st.rotor_bpf_hz, drone, sample_rate_hz=FS, t0_s=-0.5, n_samples=int(2.5 * FS), rng=rng)
    dists = np.array([1.0, 2.0, 4.0, 8.0])
    mics = np.stack([dists, np.zeros(4), np.full(4, 1.5)], axis=-1)
    (y,) = propagate(src, Trajectory(st.t_s, st.position_m), [mics], sample_rate_hz=FS, n_samples=2 * FS,
                     speed_of_sound_m_s=C, source_t0_s=-0.5)
    spl = 20 * np.log10(np.sqrt(np.mean(y[:, FS // 10:] ** 2, axis=1)) / 20e-6)
    assert abs(spl[0] - drone.spl_1m_db) < 0.5, spl
    expected = spl[0] - 20 * np.log10(dists)
    assert np.all(np.abs(spl - expected) < 0.5), (spl, expected)


def band_db(y: np.ndarray, lo: float, hi: float) -> float:
    f = np.fft.rfftfreq(y.size, 1.0 / FS)
    p = np.abs(np.fft.rfft(y)) ** 2
    return 10 * np.log10(p[(f >= lo) & (f < hi)].sum())


def test_blocked_direct_path_attenuates_above_1khz_by_10db(rng):
    x = noise(rng, 1.5, fmax_hz=10000.0)
    src, mic = (0.0, 0.0, 1.2), np.array([[6.0, 0.0, 1.0]])
    shelf = Box("shelf", (2.8, -2.0, 0.0), (3.3, 2.0, 2.0))
    kw = dict(sample_rate_hz=FS, n_samples=FS, speed_of_sound_m_s=C, source_t0_s=-0.5)
    (free,) = propagate(x, Trajectory.static(src), [mic], **kw)
    (blocked,) = propagate(x, Trajectory.static(src), [mic], obstacles=[shelf], **kw)
    hi = band_db(free[0], 1000, 10000) - band_db(blocked[0], 1000, 10000)
    lo = band_db(free[0], 150, 400) - band_db(blocked[0], 150, 400)
    assert hi >= 10.0, hi
    assert lo < hi - 3.0, (lo, hi)  # diffraction lets low frequencies round the shelf


def test_diffracted_arrival_comes_from_the_edge(rng):
    """Behind a shelf the wave arrives from the shelf's top edge, not from the source."""
    x = noise(rng, 1.5)
    src = (0.0, 0.0, 1.3)
    centre = np.array([4.0, 0.0, 1.3])
    mics = centre + np.array([[0.0, 0.0, -0.05], [0.0, 0.0, 0.05]])  # a vertical pair
    # long and 2 m high: over the top (0.7 m up) beats under it (1.3 m down) and round the ends
    shelf = Box("shelf", (1.8, -5.0, 0.0), (2.2, 5.0, 2.0))
    (y,) = propagate(x, Trajectory.static(src), [mics], sample_rate_hz=FS, n_samples=FS, speed_of_sound_m_s=C,
                     source_t0_s=-0.5, obstacles=[shelf])
    edge = np.array([2.2, 0.0, 2.0])
    geo_edge = (np.linalg.norm(edge - mics[0]) - np.linalg.norm(edge - mics[1])) / C * FS
    assert abs(tdoa_samples(y) - geo_edge) < 0.1
    assert abs(geo_edge) > 0.5  # the straight line would give 0 (source level with the pair)


def test_maekawa_values():
    # N = 2 delta f / c: delta 0.343 m at 500 Hz -> N = 1 -> 10 log10(23) = 13.6 dB
    assert maekawa_db(np.array([0.343]), 500.0, 343.0)[0] == pytest.approx(13.617, abs=0.01)
    assert maekawa_db(np.array([0.0]), 500.0, 343.0)[0] == 0.0
    assert maekawa_db(np.array([10.0]), 8000.0, 343.0)[0] == pytest.approx(25.0)


def test_leg_detour_over_a_thin_wall_is_exact():
    box = Box("wall", (1.99, -50.0, 0.0), (2.01, 50.0, 2.0))
    p = np.array([[0.0, 0.0, 1.0]])
    q = np.array([[4.0, 0.0, 1.0]])
    blocked, length, v = leg_detour(p, q, box, floor_z_m=0.0)
    assert blocked[0]
    assert length[0] == pytest.approx(2 * np.hypot(1.99, 1.0) + 0.02, abs=1e-6)
    assert v[0] == pytest.approx([2.01, 0.0, 2.0])
    blocked, length, _ = leg_detour(p, np.array([[4.0, 0.0, 3.5]]), box, floor_z_m=0.0)
    assert not blocked[0] and length[0] == pytest.approx(np.hypot(4.0, 2.5))


def test_render_source_static_in_a_site_matches_geometry(rng):
    from aim_mav.config import load_site
    from aim_mav.sim import render_source

    site = load_site("paper_lab_los")
    x = noise(rng, 1.5)
    src = (12.0, 6.0, 1.5)
    audio = render_source(x, src, site, sample_rate_hz=FS, n_samples=FS, source_t0_s=-0.5, reflections=False)
    mics = site.arrays[0].mics_site_m()
    c = site.speed_of_sound_m_s
    y = audio["a1"]
    assert y.shape == (6, FS)
    geo = (np.linalg.norm(np.asarray(src) - mics[0]) - np.linalg.norm(np.asarray(src) - mics[3])) / c * FS
    assert abs(tdoa_samples(y[[0, 3]]) - geo) < 0.1
