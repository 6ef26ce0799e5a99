"""Source signals: rotor sound, tones, narrow-band noise, speech-like babble, ambient noise.

Every source signal is the sound pressure in pascal that the source would produce at
1 m in free field (``p_1m``); :func:`aim_mav.sim.propagation.propagate` divides by the
path length in metres (1/r spreading), so a receiver at r hears ``p_1m(t - r/c) / r``.
SPL in dB is ``20 log10(p_rms / 20 uPa)``.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.fft as sfft
from scipy.signal import lfilter

from aim_mav.config import DroneProfile

__all__ = [
    "P_REF_PA",
    "spl_to_rms_pa",
    "rms_to_spl_db",
    "rotor_sound",
    "bpf_from_rpm",
    "tone",
    "band_noise",
    "speech_like",
    "coloured_noise",
    "diffuse_noise",
    "self_noise",
]

P_REF_PA = 20e-6


def spl_to_rms_pa(spl_db: float) -> float:
    """p_rms = 20 uPa * 10^(SPL / 20)."""
    return P_REF_PA * 10.0 ** (spl_db / 20.0)


def rms_to_spl_db(rms_pa: float) -> float:
    return 20.0 * math.log10(max(rms_pa, 1e-30) / P_REF_PA)


def _upsample(t_ctrl: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.stack([np.interp(t, t_ctrl, v) for v in np.atleast_2d(values)])


def coloured_noise(rng: np.random.Generator, n: int, sample_rate_hz: int, *, slope_db_oct: float = 0.0,
                   f_lo_hz: float = 20.0, f_hi_hz: float | None = None, n_ch: int = 1) -> np.ndarray:
    """Gaussian noise [shape=(n_ch, n)] of unit rms with a spectral slope (dB/octave) in [f_lo, f_hi]."""
    f_hi_hz = f_hi_hz or 0.45 * sample_rate_hz
    n_fft = sfft.next_fast_len(n, real=True)
    spec = rng.standard_normal((n_ch, n_fft // 2 + 1)) + 1j * rng.standard_normal((n_ch, n_fft // 2 + 1))
    f = np.fft.rfftfreq(n_fft, 1.0 / sample_rate_hz)
    shape = np.where((f >= f_lo_hz) & (f <= f_hi_hz), (np.maximum(f, f_lo_hz) / 1000.0) ** (slope_db_oct / 6.0206), 0.0)
    x = sfft.irfft(spec * shape, n_fft, axis=-1)[:, :n]
    return x / np.maximum(x.std(axis=-1, keepdims=True), 1e-30)


def bpf_from_rpm(rpm: np.ndarray, n_blades: int) -> np.ndarray:
    """F_BPF = n_blades * rpm / 60 (e.g. motor rpm from ESC telemetry -> :func:`rotor_sound`)."""
    return np.asarray(rpm, float) * n_blades / 60.0


def rotor_sound(
    t_ctrl_s: np.ndarray,
    rotor_bpf_hz: np.ndarray,
    profile: DroneProfile,
    *,
    sample_rate_hz: int,
    t0_s: float,
    n_samples: int,
    rng: np.random.Generator,
    amplitude_exponent: float = 2.0,
) -> np.ndarray:
    """The drone's sound pressure at 1 m [shape=(n_samples,)], starting at time ``t0_s``.

    Rotor i with BPF F_i(t) radiates ``sum_k a_k (F_i/F_hover)^e sin(k theta_B,i + phi_ik)``
    with ``theta_B,i = 2 pi int F_i dt`` (phase integrated from the varying frequency) and
    harmonic levels ``profile.sound.harmonics_db``; plus the once-per-revolution shaft line
    ``sin(theta_B,i / n_blades)`` at ``shaft_line_db``; plus broadband rotor noise (pink,
    150 Hz-12 kHz, one signal for the whole drone) ``broadband_db`` below the total tonal
    power. Rotor phases are random (seeded). Calibration: in hover the total rms is that of
    ``profile.spl_1m_db`` at 1 m. The amplitude grows as (F/F_hover)^e (e=2: acoustic power
    ~ rpm^4, a low estimate of the rpm^5-6 law of tonal rotor noise, kept mild on purpose).
    The rotors are treated as one point source at the drone's centre (arms ~0.1 m).
    """
    fs = float(sample_rate_hz)
    t = t0_s + np.arange(n_samples) / fs
    n_rot = rotor_bpf_hz.shape[0]
    harm = 10.0 ** (np.asarray(profile.sound.harmonics_db, float) / 20.0)
    shaft = 10.0 ** (profile.sound.shaft_line_db / 20.0)
    tonal_power_hover = n_rot * 0.5 * (np.sum(harm**2) + shaft**2)
    bb_power = tonal_power_hover * 10.0 ** (profile.sound.broadband_db / 10.0)
    scale = spl_to_rms_pa(profile.spl_1m_db) / math.sqrt(tonal_power_hover + bb_power)
    bpf = _upsample(t_ctrl_s, rotor_bpf_hz, t)  # (n_rot, n)
    nyq = 0.5 * fs
    out = np.zeros(n_samples)
    phases = rng.uniform(0.0, 2.0 * math.pi, size=(n_rot, harm.size + 1))
    n_h = int(np.sum(np.arange(1, harm.size + 1) * profile.bpf_range_hz[1] < nyq))
    # complex amplitudes c_k = a_k e^{i phi_k}: sum_k a_k sin(k theta + phi_k) = Im(sum_k c_k z^k),
    # z = e^{i theta}, evaluated by Horner's rule (one exp per sample instead of one sin per harmonic)
    coef = (harm[:n_h] * np.exp(1j * phases[:, :n_h])).astype(np.complex64)  # (n_rot, n_h)
    chunk = 1 << 15
    for i in range(n_rot):
        theta = (2.0 * math.pi / fs) * np.cumsum(bpf[i])
        theta -= theta[0]
        amp = scale * (bpf[i] / profile.hover_bpf_hz) ** amplitude_exponent
        for a in range(0, n_samples, chunk):
            th = theta[a:a + chunk]
            z = np.exp(1j * th).astype(np.complex64)  # phase in float64, the sum in single precision
            acc = np.full(th.shape, coef[i, n_h - 1], dtype=np.complex64)
            for k in range(n_h - 2, -1, -1):
                acc *= z
                acc += coef[i, k]
            acc *= z
            sig = acc.imag + shaft * np.sin(th / profile.n_blades + phases[i, -1])
            out[a:a + chunk] += amp[a:a + chunk] * sig
    mean_amp = np.mean((bpf / profile.hover_bpf_hz) ** amplitude_exponent, axis=0)
    bb = coloured_noise(rng, n_samples, sample_rate_hz, slope_db_oct=-3.0, f_lo_hz=150.0, f_hi_hz=min(12000.0, 0.45 * fs))[0]
    out += scale * math.sqrt(bb_power) * mean_amp * bb
    return out


def tone(frequency_hz: float, spl_1m_db: float, *, sample_rate_hz: int, t0_s: float, n_samples: int,
         rng: np.random.Generator) -> np.ndarray:
    """A steady sine at ``spl_1m_db`` (rms) at 1 m, random phase."""
    t = t0_s + np.arange(n_samples) / sample_rate_hz
    return math.sqrt(2.0) * spl_to_rms_pa(spl_1m_db) * np.sin(2 * math.pi * frequency_hz * t + rng.uniform(0, 2 * math.pi))


def band_noise(centre_hz: float, bandwidth_hz: float, spl_1m_db: float, *, sample_rate_hz: int, n_samples: int,
               rng: np.random.Generator) -> np.ndarray:
    """Gaussian noise flat in [centre - bw/2, centre + bw/2] at ``spl_1m_db`` at 1 m."""
    lo, hi = centre_hz - 0.5 * bandwidth_hz, centre_hz + 0.5 * bandwidth_hz
    return spl_to_rms_pa(spl_1m_db) * coloured_noise(rng, n_samples, sample_rate_hz, f_lo_hz=max(lo, 1.0), f_hi_hz=hi)[0]


def speech_like(spl_1m_db: float, *, sample_rate_hz: int, n_samples: int, rng: np.random.Generator) -> np.ndarray:
    """A speech-like source: a glottal pulse train (F0 100-220 Hz, wandering) through three
    formant resonators that change per syllable (~4 syllables/s), syllabic envelope and
    pauses, plus a little fricative noise. Rms over the active parts = ``spl_1m_db`` at 1 m.
    """
    fs = float(sample_rate_hz)
    syll = int(0.25 * fs)
    n_syl = n_samples // syll + 1
    f0 = 100.0 + 120.0 * rng.random() + np.cumsum(rng.normal(0, 6.0, n_syl))
    f0 = np.clip(f0, 90.0, 240.0)
    f0_s = np.repeat(f0, syll)[:n_samples]
    phase = np.cumsum(f0_s) / fs
    pulses = np.diff(np.floor(phase), prepend=0.0)
    glottal = lfilter([1.0], [1.0, -0.97], pulses)  # -6 dB/oct source tilt
    formants = np.array([[730, 1090, 2440], [270, 2290, 3010], [300, 870, 2240], [530, 1840, 2480], [660, 1720, 2410]])
    out = np.zeros(n_samples)
    active = rng.random(n_syl) > 0.25  # pauses
    for j in range(n_syl):
        a, b = j * syll, min((j + 1) * syll, n_samples)
        if a >= n_samples or not active[j]:
            continue
        seg = glottal[max(0, a - 512):b]
        y = np.zeros_like(seg)
        for f, bw in zip(formants[rng.integers(len(formants))], (80.0, 100.0, 120.0)):
            r = math.exp(-math.pi * bw / fs)
            y += lfilter([1.0 - r], [1.0, -2 * r * math.cos(2 * math.pi * f / fs), r * r], seg)
        y = y[-(b - a):]
        env = np.sin(np.linspace(0, math.pi, b - a)) ** 0.7
        out[a:b] = y * env
    out += 0.02 * np.std(out) * coloured_noise(rng, n_samples, sample_rate_hz, f_lo_hz=2000.0, f_hi_hz=min(8000.0, 0.45 * fs))[0]
    rms = math.sqrt(np.mean(out[out != 0] ** 2)) if np.any(out != 0) else 1.0
    return out * spl_to_rms_pa(spl_1m_db) / rms


def self_noise(spl_db: float, n_mics: int, n_samples: int, rng: np.random.Generator) -> np.ndarray:
    """Microphone self-noise [shape=(n_mics, n_samples)]: white, independent, ``spl_db`` equivalent input level."""
    return spl_to_rms_pa(spl_db) * rng.standard_normal((n_mics, n_samples), dtype=np.float32)


def diffuse_noise(spl_db: float, mics_m: np.ndarray, n_samples: int, *, sample_rate_hz: int, speed_of_sound_m_s: float,
                  rng: np.random.Generator, slope_db_oct: float = -3.0, f_lo_hz: float = 50.0) -> np.ndarray:
    """Spherically isotropic (diffuse) ambient noise [shape=(n_mics, n_samples)] at ``spl_db``.

    Properly diffuse-coherent: at each frequency the cross-spectral coherence between mics
    i and j is ``sinc(2 f d_ij / c)`` (numpy's normalised sinc; Cook et al. 1955), imposed
    by mixing independent pink-ish spectra with a square root of the coherence matrix
    (Habets & Gannot 2007), one matrix per 20 Hz cell.
    """
    n_mics = mics_m.shape[0]
    n_fft = sfft.next_fast_len(n_samples, real=True)
    n_f = n_fft // 2 + 1
    df = sample_rate_hz / n_fft
    d = np.linalg.norm(mics_m[:, None, :] - mics_m[None, :, :], axis=-1)
    cell_hz = 20.0
    per_cell = max(1, int(round(cell_hz / df)))
    starts = np.arange(0, n_f, per_cell)
    f_mid = (starts + 0.5 * per_cell) * df
    gam = np.sinc(2.0 * f_mid[:, None, None] * d[None] / speed_of_sound_m_s)
    w, v = np.linalg.eigh(gam)
    mixers = v * np.sqrt(np.clip(w, 0.0, None))[:, None, :]  # (n_cells, n_mics, n_mics): C C^T = Gamma
    f = np.arange(n_f) * df
    shape = np.where(f >= f_lo_hz, (np.maximum(f, f_lo_hz) / 1000.0) ** (slope_db_oct / 6.0206), 0.0)
    spec = np.empty((n_mics, n_f), np.complex64)
    spec.real = rng.standard_normal((n_mics, n_f), dtype=np.float32)
    spec.imag = rng.standard_normal((n_mics, n_f), dtype=np.float32)
    spec *= shape.astype(np.float32)
    mixers = mixers.astype(np.float32)
    for k, a in enumerate(starts):
        spec[:, a:a + per_cell] = mixers[k] @ spec[:, a:a + per_cell]
    x = sfft.irfft(spec, n_fft, axis=-1)[:, :n_samples]
    x *= spl_to_rms_pa(spl_db) / max(math.sqrt(np.mean(x**2)), 1e-30)
    return x
