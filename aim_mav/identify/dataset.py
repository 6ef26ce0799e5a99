"""Training data for the identifier (numpy only; the torch part is tools/train_identifier.py).

* :func:`load_clip_folder`: labelled clips, one sub-folder per profile name (the user's
  own recordings: ``my_drones/dji_mini2/*.wav``, ``my_drones/generic_5inch/*.wav``).
* :func:`augment`: the augmentations the model is trained with, drawn from a seeded
  generator: a small pitch shift (rpm a few per cent off the recordings), added noise at
  a random drone-to-noise level (SNR) with a random spectral tilt (white to pink, as
  rooms and microphones give), and a random overall gain.
* :func:`split_groups`: a held-out split by recording (never windows of one recording on
  both sides of the split).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.signal import resample_poly

from aim_mav.audio.recording import read_wav
from aim_mav.errors import AudioFormatError, ConfigError
from aim_mav.identify.features import FeatureSpec, clip_features, resample_to

__all__ = ["Clip", "Augmentation", "BACKGROUND", "load_clip_folder", "augment", "background_clips", "split_groups", "windows_of"]

BACKGROUND = "_background"   # the class of "no drone" sound; answered as "unknown"


@dataclass(frozen=True, eq=False)
class Clip:
    """One labelled mono recording at the model's rate; ``group`` names its source file or render."""

    label: str
    group: str
    audio: np.ndarray   # [shape=(n_samples,)]
    sample_rate_hz: int


def load_clip_folder(root: str | os.PathLike[str], spec: FeatureSpec, *, channel: int = 0) -> list[Clip]:
    """Every ``root/<label>/*.wav`` as a :class:`Clip`, resampled to ``spec.sample_rate_hz``.

    Clips shorter than one window are skipped with no error only if the folder still
    holds a usable clip per label; a label with none, or a root with fewer than two labels,
    is a ConfigError.
    """
    root = Path(root)
    if not root.is_dir():
        raise ConfigError(f"{root}: no such folder of labelled clips (one sub-folder per profile name)")
    clips: list[Clip] = []
    labels = sorted(d.name for d in root.iterdir() if d.is_dir() and not d.name.startswith("."))
    for label in labels:
        files = sorted((root / label).glob("*.wav"))
        n_ok = 0
        for f in files:
            fs, x = read_wav(f)
            if channel >= x.shape[0]:
                raise AudioFormatError(f"{f}: has {x.shape[0]} channel(s); channel {channel} asked for")
            y = resample_to(x[channel], fs, spec.sample_rate_hz)
            if y.size < spec.window_samples:
                continue
            clips.append(Clip(label, f"{label}/{f.name}", y, spec.sample_rate_hz))
            n_ok += 1
        if n_ok == 0:
            raise ConfigError(f"{root / label}: no WAV clip of at least {spec.window_s:g} s")
    if len(labels) < 2:
        raise ConfigError(f"{root}: {len(labels)} labelled sub-folder(s); the identifier needs at least 2 classes")
    return clips


@dataclass(frozen=True)
class Augmentation:
    """Ranges the augmentations are drawn from (uniformly).

    ``pitch_rel``: relative pitch (rpm) shift, +-; ``snr_db``: drone power over added noise
    power; ``noise_tilt_db_oct``: noise spectral slope (0 white, -3 pink); ``gain_db``:
    overall gain; ``p_noise``: probability of adding noise at all.
    """

    pitch_rel: float = 0.03
    snr_db: tuple[float, float] = (5.0, 30.0)
    noise_tilt_db_oct: tuple[float, float] = (-4.0, 0.0)
    gain_db: tuple[float, float] = (-20.0, 20.0)
    p_noise: float = 0.8


def _tilted_noise(rng: np.random.Generator, n: int, fs: float, tilt_db_oct: float) -> np.ndarray:
    """Gaussian noise with power spectral slope ``tilt_db_oct`` dB per octave (above 50 Hz)."""
    spec = rng.standard_normal(n // 2 + 1) + 1j * rng.standard_normal(n // 2 + 1)
    f = np.fft.rfftfreq(n, 1.0 / fs)
    spec *= (np.maximum(f, 50.0) / 1000.0) ** (tilt_db_oct / (20.0 * np.log10(2.0)))
    y = np.fft.irfft(spec, n)
    return y / (np.std(y) + 1e-30)


def augment(x: np.ndarray, fs: float, rng: np.random.Generator, aug: Augmentation = Augmentation()) -> np.ndarray:
    """One random augmentation of a mono clip (pitch shift, then noise, then gain)."""
    y = np.asarray(x, dtype=np.float64)
    if aug.pitch_rel > 0:
        r = 1.0 + rng.uniform(-aug.pitch_rel, aug.pitch_rel)      # frequencies scale by r
        down = int(round(1000 * r))
        if down != 1000:
            y = resample_poly(y, 1000, down)
    if rng.uniform() < aug.p_noise:
        p_sig = np.mean(y**2)
        snr = rng.uniform(*aug.snr_db)
        noise = _tilted_noise(rng, y.size, fs, rng.uniform(*aug.noise_tilt_db_oct))
        y = y + np.sqrt(p_sig / 10 ** (snr / 10.0)) * noise
    return y * 10 ** (rng.uniform(*aug.gain_db) / 20.0)


def split_groups(groups: Sequence[str], labels: Sequence[str], *, fraction: float, rng: np.random.Generator) -> set[str]:
    """Pick about ``fraction`` of the groups of every label (at least one, leaving one) to hold out."""
    held: set[str] = set()
    for label in sorted(set(labels)):
        g = sorted({gr for gr, lb in zip(groups, labels) if lb == label})
        k = min(max(1, int(round(fraction * len(g)))), len(g) - 1)
        if k <= 0:
            continue
        held.update(rng.choice(g, size=k, replace=False).tolist())
    return held


def windows_of(clips: Sequence[Clip], spec: FeatureSpec, classes: Sequence[str], *, rng: np.random.Generator | None = None,
               copies: int = 0, aug: Augmentation = Augmentation()) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Features of every clip (plus ``copies`` augmented versions of each when ``rng`` is given).

    Returns X [shape=(n, n_frames, n_features)] float32, y [shape=(n,)] class indices and
    the index of the clip each window came from.
    """
    index = {c: i for i, c in enumerate(classes)}
    plan = spec.mfcc_plan()
    xs, ys, gs = [], [], []
    for ci, clip in enumerate(clips):
        versions = [clip.audio]
        if rng is not None:
            versions += [augment(clip.audio, clip.sample_rate_hz, rng, aug) for _ in range(copies)]
        for v in versions:
            if v.size < spec.window_samples:
                continue
            f = clip_features(v, spec, plan=plan)
            xs.append(f)
            ys.append(np.full(len(f), index[clip.label]))
            gs.append(np.full(len(f), ci))
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(gs)


def background_clips(rng: np.random.Generator, n: int, *, duration_s: float, sample_rate_hz: int) -> list[Clip]:
    """``n`` clips of sound with no drone in it, labelled :data:`BACKGROUND`.

    Each is Gaussian noise with a random spectral tilt (-6..+1 dB/octave), with
    probability 0.5 plus 1-3 steady tones (80 Hz-4 kHz, 0-20 dB over the noise), with
    probability 0.3 amplitude-modulated at 2-8 Hz (speech-like level changes). The model
    learns to call such sound "unknown" rather than force it into a drone class.
    """
    out = []
    m = int(round(duration_s * sample_rate_hz))
    t = np.arange(m) / sample_rate_hz
    for i in range(n):
        x = _tilted_noise(rng, m, sample_rate_hz, rng.uniform(-6.0, 1.0))
        if rng.uniform() < 0.5:
            for _ in range(int(rng.integers(1, 4))):
                f = float(np.exp(rng.uniform(np.log(80.0), np.log(4000.0))))
                x = x + 10 ** (rng.uniform(0.0, 20.0) / 20.0) * np.sqrt(2) * np.sin(2 * np.pi * f * t + rng.uniform(0, 6.3))
        if rng.uniform() < 0.3:
            x = x * (1.0 + 0.9 * np.sin(2 * np.pi * rng.uniform(2.0, 8.0) * t))
        out.append(Clip(BACKGROUND, f"background/{i}", x * 10 ** (rng.uniform(-40.0, 0.0) / 20.0), sample_rate_hz))
    return out
