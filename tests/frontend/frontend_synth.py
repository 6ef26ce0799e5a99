"""Test-only synthesiser of drone-like array audio in the free field (exact fractional delays).

Not the project's simulator (aim_mav.sim): a small, independent reference so the front
end's tests and benchmarks do not depend on the code they judge. Units: pascal.

Source: rotors, each a BPF with slow rpm wander (``rpm_jitter`` rms, ~0.2 s correlation)
radiating harmonics at ``harmonics_db`` and a once-per-revolution line, plus broadband
rotor noise (flat to 1 kHz, then -3 dB/octave, ``broadband_db`` against the tonal power).
Level ``spl_1m_db`` at 1 m, 1/r spreading, delay r/c to every microphone (spherical
wave, exact: tones through their phase function, noise through a frequency-domain delay).
Noise: diffuse ambient (``ambient_db`` SPL, pink, 64 plane waves from random directions,
so it is correlated between close microphones as a diffuse field is) and independent
white self-noise per microphone (``self_noise_db`` SPL).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

P_REF = 20e-6
DJI_HARMONICS_DB = (0, -2, -5, -7, -9, -11, -13, -15, -17, -19)


@dataclass(frozen=True)
class Rotor:
    bpf_hz: float
    level_db: float = 0.0        # relative to the other rotors
    n_blades: int = 2


def _smooth_noise(rng: np.random.Generator, n: int, fs: float, corr_s: float) -> np.ndarray:
    k = max(1, int(corr_s * fs))
    # one value every k samples, linearly interpolated (smooth wander), unit rms
    m = n // k + 3
    pts = rng.standard_normal(m)
    t = np.arange(n) / k
    return np.interp(t, np.arange(m), pts)


def rotor_phase(rng: np.random.Generator, n: int, fs: float, bpf_hz: float, jitter: float) -> np.ndarray:
    """Cumulative phase (cycles) of the BPF over n samples, with slow relative wander."""
    f = bpf_hz * (1.0 + jitter * _smooth_noise(rng, n, fs, 0.2))
    return np.cumsum(f) / fs + rng.uniform()


def _shaped_noise(rng: np.random.Generator, n: int, fs: float, kind: str) -> np.ndarray:
    spec = rng.standard_normal(n // 2 + 1) + 1j * rng.standard_normal(n // 2 + 1)
    f = np.fft.rfftfreq(n, 1 / fs)
    if kind == "pink":
        g = 1.0 / np.sqrt(np.maximum(f, 50.0))
    elif kind == "rotor":
        g = 1.0 / np.sqrt(np.maximum(f, 1000.0))
        g[f < 100] = 0
    else:
        g = np.ones_like(f)
    x = np.fft.irfft(spec * g, n)
    return x / np.sqrt(np.mean(x**2))


def _delay(x_spec: np.ndarray, n: int, fs: float, delay_s: np.ndarray) -> np.ndarray:
    f = np.fft.rfftfreq(n, 1 / fs)
    return np.fft.irfft(x_spec[None, :] * np.exp(-2j * np.pi * f[None, :] * delay_s[:, None]), n, axis=-1)


def render(
    rng: np.random.Generator,
    mics_m: np.ndarray,
    source_m: np.ndarray,
    *,
    fs: float = 48000.0,
    duration_s: float = 1.0,
    rotors: tuple[Rotor, ...] = (Rotor(328.0),) * 4,
    harmonics_db: tuple[float, ...] = DJI_HARMONICS_DB,
    shaft_line_db: float = -14.0,
    broadband_db: float = -4.0,
    rpm_jitter: float = 0.003,
    spl_1m_db: float = 77.0,
    ambient_db: float | None = 50.0,
    self_noise_db: float | None = 38.0,
    c: float = 343.0,
) -> np.ndarray:
    """Pressure at each microphone [shape=(n_mics, n_samples)], pascal."""
    mics_m = np.asarray(mics_m, float)
    n = int(round(duration_s * fs))
    t = np.arange(n) / fs
    r = np.linalg.norm(mics_m - np.asarray(source_m, float)[None, :], axis=1)
    tau = r / c
    tonal = np.zeros((len(mics_m), n))
    amps = 10 ** (np.asarray(harmonics_db) / 20)
    for rot in rotors:
        ph = rotor_phase(rng, n + int(fs * 0.1), fs, rot.bpf_hz, rpm_jitter)
        g = 10 ** (rot.level_db / 20)
        tt = np.arange(len(ph)) / fs - 0.05
        phis = rng.uniform(0, 2 * np.pi, len(amps) + 1)
        for m in range(len(mics_m)):
            phm = np.interp(t - tau[m], tt, ph)
            for k, a in enumerate(amps, start=1):
                tonal[m] += g * a * np.sin(2 * np.pi * k * phm + phis[k])
            if shaft_line_db is not None:
                tonal[m] += g * 10 ** (shaft_line_db / 20) * np.sin(2 * np.pi * phm / rot.n_blades + phis[0])
    # scale so that total power at 1 m is spl_1m_db, broadband_db below the tonal power
    p1 = P_REF * 10 ** (spl_1m_db / 20)
    tonal_pow_1m = np.mean(tonal[0] ** 2)  # tonal is still the 1 m waveform here
    bb_frac = 10 ** (broadband_db / 10)
    scale = p1 / np.sqrt(tonal_pow_1m * (1 + bb_frac))
    out = tonal * scale / r[:, None]
    bb = _shaped_noise(rng, n, fs, "rotor") * p1 * np.sqrt(bb_frac / (1 + bb_frac))
    out += _delay(np.fft.rfft(bb), n, fs, tau) / r[:, None]
    if ambient_db is not None:
        amb = np.zeros_like(out)
        n_dir = 64
        for _ in range(n_dir):
            u = rng.standard_normal(3)
            u /= np.linalg.norm(u)
            s = _shaped_noise(rng, n, fs, "pink")
            amb += _delay(np.fft.rfft(s), n, fs, -(mics_m @ u) / c)
        amb *= P_REF * 10 ** (ambient_db / 20) / np.sqrt(np.mean(amb**2))
        out += amb
    if self_noise_db is not None:
        out += rng.standard_normal(out.shape) * P_REF * 10 ** (self_noise_db / 20)
    return out


def source_signal(
    rng: np.random.Generator,
    *,
    fs: float = 48000.0,
    duration_s: float = 1.0,
    rotors: tuple[Rotor, ...] = (Rotor(328.0),) * 4,
    harmonics_db: tuple[float, ...] = DJI_HARMONICS_DB,
    shaft_line_db: float = -14.0,
    broadband_db: float = -4.0,
    rpm_jitter: float = 0.003,
    spl_1m_db: float = 77.0,
) -> np.ndarray:
    """The drone's pressure at 1 m (one channel, pascal), for room simulators."""
    one = np.zeros((1, 3))
    return render(
        rng, one, np.array([1.0, 0.0, 0.0]), fs=fs, duration_s=duration_s, rotors=rotors,
        harmonics_db=harmonics_db, shaft_line_db=shaft_line_db, broadband_db=broadband_db,
        rpm_jitter=rpm_jitter, spl_1m_db=spl_1m_db, ambient_db=None, self_noise_db=None,
    )[0]


def noise(
    rng: np.random.Generator,
    mics_m: np.ndarray,
    n: int,
    *,
    fs: float = 48000.0,
    ambient_db: float | None = 50.0,
    self_noise_db: float | None = 38.0,
    c: float = 343.0,
) -> np.ndarray:
    """Diffuse ambient plus self-noise only [shape=(n_mics, n)], pascal."""
    z = render(rng, mics_m, np.array([1e6, 0.0, 0.0]), fs=fs, duration_s=n / fs, spl_1m_db=-200.0,
               ambient_db=ambient_db, self_noise_db=self_noise_db, c=c)
    return z


def direction(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    a, e = np.radians(azimuth_deg), np.radians(elevation_deg)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def angle_error_deg(az_est_rad: float, az_true_deg: float) -> float:
    d = (np.degrees(az_est_rad) - az_true_deg + 180.0) % 360.0 - 180.0
    return abs(d)
