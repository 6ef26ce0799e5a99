"""Noise and interferers: levels, spatial coherence, Doppler of a moving source."""

from __future__ import annotations

import numpy as np
import pytest

from aim_mav.config import load_geometry
from aim_mav.sim import Trajectory, band_noise, diffuse_noise, propagate, self_noise, speech_like, tone

FS = 48000
C = 343.0


def spl_db(x: np.ndarray) -> np.ndarray:
    return 20 * np.log10(np.sqrt(np.mean(np.atleast_2d(x) ** 2, axis=-1)) / 20e-6)


def test_diffuse_noise_level_and_sinc_coherence(rng):
    mics = load_geometry("respeaker_6mic").mics_m
    x = diffuse_noise(40.0, mics, 4 * FS, sample_rate_hz=FS, speed_of_sound_m_s=C, rng=rng)
    assert np.all(np.abs(spl_db(x) - 40.0) < 0.5)
    from scipy.signal import csd, welch

    d = np.linalg.norm(mics[0] - mics[3])  # diagonal, 9.26 cm
    f, pxy = csd(x[0], x[3], fs=FS, nperseg=1024)
    _, pxx = welch(x[0], fs=FS, nperseg=1024)
    _, pyy = welch(x[3], fs=FS, nperseg=1024)
    coh = np.real(pxy) / np.sqrt(pxx * pyy)
    for f0 in (300.0, 1000.0, 1800.0, 3000.0, 5000.0):
        k = np.argmin(np.abs(f - f0))
        assert coh[k] == pytest.approx(np.sinc(2 * f[k] * d / C), abs=0.1), f0


def test_self_noise_is_independent_at_its_level(rng):
    x = self_noise(30.0, 4, 2 * FS, rng)
    assert np.all(np.abs(spl_db(x) - 30.0) < 0.1)
    assert np.abs(np.corrcoef(x)[np.triu_indices(4, 1)]).max() < 0.01


def test_interferer_levels_at_1m(rng):
    kw = dict(sample_rate_hz=FS, n_samples=2 * FS, rng=rng)
    assert spl_db(tone(600.0, 60.0, t0_s=0.0, **kw))[0] == pytest.approx(60.0, abs=0.05)
    b = band_noise(300.0, 100.0, 55.0, **kw)
    assert spl_db(b)[0] == pytest.approx(55.0, abs=0.1)
    spec = np.abs(np.fft.rfft(b)) ** 2
    f = np.fft.rfftfreq(b.size, 1 / FS)
    assert spec[(f > 250) & (f < 350)].sum() / spec.sum() > 0.99
    s = speech_like(60.0, **kw)
    assert spl_db(s[s != 0])[0] == pytest.approx(60.0, abs=0.5)


def test_tone_interferer_2m_from_the_array_is_6db_down(rng):
    x = tone(300.0, 60.0, sample_rate_hz=FS, t0_s=-0.5, n_samples=int(2.5 * FS), rng=rng)
    mics = load_geometry("respeaker_6mic").mics_m
    (y,) = propagate(x, Trajectory.static((2.0, 0.0, 0.0)), [mics], sample_rate_hz=FS, n_samples=2 * FS,
                     speed_of_sound_m_s=C, source_t0_s=-0.5)
    r = np.linalg.norm(mics - np.array([2.0, 0.0, 0.0]), axis=1)
    assert np.all(np.abs(spl_db(y) - (60.0 - 20 * np.log10(r))) < 0.1)


def test_moving_source_is_doppler_shifted():
    """f' = f c / (c - v) for a source approaching a static microphone at v."""
    v, f0 = 10.0, 1000.0
    t = np.arange(int(2.2 * FS)) / FS - 0.2
    x = np.sin(2 * np.pi * f0 * t)
    traj = Trajectory(np.array([-0.2, 2.0]), np.array([[50.0, 0.0, 0.0], [50.0 - 2.2 * v, 0.0, 0.0]]))
    (y,) = propagate(x, traj, [np.zeros((1, 3))], sample_rate_hz=FS, n_samples=FS, speed_of_sound_m_s=C,
                     source_t0_s=-0.2, out_t0_s=0.2, air_absorption=False)
    seg = y[0]  # emitted between t = 0.06 and 1.06 s, while moving
    n = 16 * seg.size
    spec = np.abs(np.fft.rfft(seg * np.hanning(seg.size), n))
    f = np.fft.rfftfreq(n, 1 / FS)
    assert f[np.argmax(spec)] == pytest.approx(f0 * C / (C - v), abs=0.3)
