"""DoA: GCC-PHAT delays, least squares vs eq. 2, per-frame accuracy on synthetic arrays."""

import numpy as np
import pytest

import frontend_synth as synth
from aim_mav.config import load_geometry
from aim_mav.errors import ConfigError
from aim_mav.frontend import (
    DoaConfig,
    DoaEstimator,
    array_pairs,
    doa_eq2,
    gcc_phat,
    iter_frames,
    ls_doa,
    tdoa_from_direction,
)

FS = 48000
C = 343.0


def _fractional_delay(x: np.ndarray, delay_s: float) -> np.ndarray:
    f = np.fft.rfftfreq(len(x), 1 / FS)
    return np.fft.irfft(np.fft.rfft(x) * np.exp(-2j * np.pi * f * delay_s), len(x))


@pytest.mark.parametrize("delay_samples", [-7.3, -0.4, 0.0, 2.25, 11.6])
def test_gcc_phat_recovers_a_fractional_delay(rng, delay_samples):
    s = rng.standard_normal(FS)
    x_j = s
    x_i = _fractional_delay(s, delay_samples / FS)  # mic i hears it later: tau_ij > 0
    frame = slice(10000, 12400)
    tau, height = gcc_phat(x_i[frame], x_j[frame], FS, max_tau_s=14 / FS, band_hz=(300, 8000))
    assert abs(tau - delay_samples / FS) < 0.25 / FS
    assert height > 0.8


def test_gcc_phat_of_unrelated_noise_is_low(rng):
    tau, height = gcc_phat(rng.standard_normal(2400), rng.standard_normal(2400), FS, max_tau_s=14 / FS)
    assert height < 0.2


def test_least_squares_on_the_diagonals_is_eq2():
    g = load_geometry("respeaker_4mic")
    d = 2 * 0.0405
    for az_deg, el_deg in [(30, 20), (-120, 55), (175, 80), (-10, 5)]:
        u = synth.direction(az_deg, el_deg)
        # paper's pairs: tau_31 (mics 3, 1) and tau_42 (mics 4, 2), 1-based
        pairs = np.array([[2, 0], [3, 1]])
        tau = tdoa_from_direction(g.mics_m, pairs, u, C) + np.array([3e-6, -2e-6])  # inconsistent on purpose
        diff = g.mics_m[pairs[:, 0]] - g.mics_m[pairs[:, 1]]
        az_ls, el_ls, _ = ls_doa(diff, tau, C)
        az_2, el_2 = doa_eq2(tau[0], tau[1], diagonal_m=d, speed_of_sound_m_s=C)
        assert az_ls == pytest.approx(az_2, abs=1e-12)
        assert el_ls == pytest.approx(el_2, abs=1e-9)
        # and with exact delays over all six pairs LS gives the truth
        allp = array_pairs(4)
        tau6 = tdoa_from_direction(g.mics_m, allp, u, C)
        az6, el6, _ = ls_doa(g.mics_m[allp[:, 0]] - g.mics_m[allp[:, 1]], tau6, C)
        assert np.degrees(az6) == pytest.approx(az_deg, abs=1e-9)
        assert np.degrees(el6) == pytest.approx(el_deg, abs=1e-6)


def test_non_planar_geometry_is_refused():
    g = load_geometry("respeaker_6mic")
    mics = g.mics_m.copy()
    mics[0, 2] = 0.01
    g3 = type(g)(g.name, mics, g.device_channels, g.channels)
    with pytest.raises(ConfigError, match="planar"):
        DoaEstimator(g3, sample_rate_hz=FS, speed_of_sound_m_s=C, n_samples=2400)


@pytest.fixture(scope="module")
def six_mic_scenes():
    """Short free-field renders of a drone at a few directions (cached for the module)."""
    rng = np.random.default_rng(7)
    g = load_geometry("respeaker_6mic")
    scenes = []
    for az, el, r in [(20.0, 15.0, 3.0), (-100.0, 45.0, 6.0), (160.0, 70.0, 4.0), (-35.0, 30.0, 8.0)]:
        x = synth.render(rng, g.mics_m, synth.direction(az, el) * r, fs=FS, duration_s=0.5, c=C)
        scenes.append((az, el, x))
    return g, scenes


@pytest.mark.parametrize("method", ["srp", "ls"])
def test_doa_per_frame_on_synthetic_six_mic(six_mic_scenes, method):
    g, scenes = six_mic_scenes
    cfg = DoaConfig() if method == "srp" else DoaConfig(method="ls", refine=False)
    est = DoaEstimator(g, sample_rate_hz=FS, speed_of_sound_m_s=C, n_samples=2400, config=cfg)
    az_err, el_err = [], []
    for az, el, x in scenes:
        for _, fr in iter_frames(x, FS):
            d = est.estimate(est.spectra(fr))
            az_err.append(synth.angle_error_deg(d.azimuth_rad, az))
            el_err.append(abs(np.degrees(d.elevation_rad) - el))
            assert 0.0 <= d.quality <= 1.0
    tol = {"srp": (0.5, 1.0), "ls": (1.5, 3.0)}[method]
    assert np.median(az_err) < tol[0]
    assert np.median(el_err) < tol[1]


def test_dead_microphone_is_left_out(six_mic_scenes):
    g, scenes = six_mic_scenes
    az, el, x = scenes[1]
    est = DoaEstimator(g, sample_rate_hz=FS, speed_of_sound_m_s=C, n_samples=2400)
    live = np.ones(6, bool)
    live[2] = False
    fr = x[:, 2400:4800].copy()
    fr[2] = 0.0
    d = est.estimate(est.spectra(fr), live=live)
    assert synth.angle_error_deg(d.azimuth_rad, az) < 2.0
    assert abs(np.degrees(d.elevation_rad) - el) < 3.0


def test_quality_separates_a_drone_from_uncorrelated_noise(six_mic_scenes, rng):
    g, scenes = six_mic_scenes
    est = DoaEstimator(g, sample_rate_hz=FS, speed_of_sound_m_s=C, n_samples=2400)
    d = est.estimate(est.spectra(scenes[0][2][:, :2400]))
    n = est.estimate(est.spectra(rng.standard_normal((6, 2400))))
    assert d.quality > 0.5 and n.quality < 0.1
    assert d.sharpness > 0.5 and n.sharpness < 0.1
    assert d.residual_s < 0.1 / FS < n.residual_s


@pytest.mark.parametrize("name", ["respeaker_4mic", "respeaker_usb_v2"])
def test_doa_on_the_four_mic_arrays(rng, name):
    g = load_geometry(name)
    est = DoaEstimator(g, sample_rate_hz=FS, speed_of_sound_m_s=C, n_samples=2400)
    az_err, el_err = [], []
    for az, el in [(75.0, 25.0), (-140.0, 55.0)]:
        x = synth.render(rng, g.mics_m, synth.direction(az, el) * 4.0, fs=FS, duration_s=0.25, c=C)
        for _, fr in iter_frames(x, FS):
            d = est.estimate(est.spectra(fr))
            az_err.append(synth.angle_error_deg(d.azimuth_rad, az))
            el_err.append(abs(np.degrees(d.elevation_rad) - el))
    assert np.median(az_err) < 1.0 and np.median(el_err) < 1.5


def test_least_squares_start_changes_no_direction(six_mic_scenes):
    """The grid start alone (default) and grid + least-squares candidates converge to the same maximum."""
    g, scenes = six_mic_scenes
    grid = DoaEstimator(g, sample_rate_hz=FS, speed_of_sound_m_s=C, n_samples=2400)
    both = DoaEstimator(g, sample_rate_hz=FS, speed_of_sound_m_s=C, n_samples=2400, config=DoaConfig(ls_start=True))
    for _, _, x in scenes:
        for _, fr in iter_frames(x, FS):
            a, b = grid.estimate(grid.spectra(fr)), both.estimate(both.spectra(fr))
            assert synth.angle_error_deg(a.azimuth_rad, np.degrees(b.azimuth_rad)) < 0.05
            assert abs(np.degrees(a.elevation_rad - b.elevation_rad)) < 0.05


def test_a_line_array_gives_no_direction(rng):
    """Collinear microphones cannot resolve a direction in the plane: no estimate, not a guess."""
    g = load_geometry("respeaker_6mic")
    line = np.zeros((4, 3))
    line[:, 0] = [-0.045, -0.015, 0.015, 0.045]
    g_line = type(g)("line4", line, 4, (0, 1, 2, 3))
    est = DoaEstimator(g_line, sample_rate_hz=FS, speed_of_sound_m_s=C, n_samples=2400)
    x = synth.render(rng, line, synth.direction(30.0, 20.0) * 4.0, fs=FS, duration_s=0.05, c=C)
    assert est.estimate(est.spectra(x)) is None
