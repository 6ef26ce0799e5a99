"""The identifier's input: MFCC sequences over fixed windows of a mono clip.

A clip becomes ``n_windows`` model inputs of ``n_frames`` MFCC frames each
(:func:`clip_features`), windows ``step_s`` apart. The feature parameters travel with the
model in its metadata (:class:`FeatureSpec`), so training and inference cannot disagree.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from fractions import Fraction
from typing import Any

import numpy as np
from scipy.signal import resample_poly

from aim_mav.errors import AudioFormatError
from aim_mav.frontend.mfcc import MfccPlan

__all__ = ["FeatureSpec", "clip_features", "resample_to", "check_mono"]


@dataclass(frozen=True)
class FeatureSpec:
    """Feature parameters shared by training and inference.

    ``sample_rate_hz`` is the rate the model was trained at (other rates are resampled);
    MFCC parameters as :func:`aim_mav.frontend.mfcc.mfcc`; one model input covers
    ``window_s`` of audio (``n_frames`` MFCC frames), consecutive inputs of a clip start
    ``step_s`` apart. With ``drop_c0`` the level coefficient c0 is left out, so the
    features do not depend on microphone gain or distance (only on the spectral shape).
    """

    sample_rate_hz: int = 48000
    n_mfcc: int = 32
    n_mels: int = 64
    fmin_hz: float = 50.0
    fmax_hz: float = 4000.0
    frame_s: float = 0.05
    hop_s: float = 0.025
    window_s: float = 0.5
    step_s: float = 0.25
    drop_c0: bool = True

    @property
    def frame_samples(self) -> int:
        return int(round(self.frame_s * self.sample_rate_hz))

    @property
    def hop_samples(self) -> int:
        return int(round(self.hop_s * self.sample_rate_hz))

    @property
    def window_samples(self) -> int:
        return int(round(self.window_s * self.sample_rate_hz))

    @property
    def n_frames(self) -> int:
        """MFCC frames in one model input: 1 + (window - frame) // hop."""
        return 1 + (self.window_samples - self.frame_samples) // self.hop_samples

    @property
    def step_frames(self) -> int:
        return max(1, int(round(self.step_s / self.hop_s)))

    @property
    def n_features(self) -> int:
        return self.n_mfcc - (1 if self.drop_c0 else 0)

    def mfcc_plan(self) -> MfccPlan:
        """The precomputed MFCC of these parameters (build once, call per clip), in float32
        arithmetic (training and inference both use it)."""
        return MfccPlan.create(
            self.sample_rate_hz, n_mfcc=self.n_mfcc, n_mels=self.n_mels, fmin_hz=self.fmin_hz,
            fmax_hz=self.fmax_hz, frame_s=self.frame_s, hop_s=self.hop_s, dtype=np.float32,
        )

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], *, source: str) -> FeatureSpec:
        """Build from metadata; unknown or missing keys are a ValueError naming ``source``."""
        names = {f.name: f.type for f in fields(cls)}
        extra = set(d) - set(names)
        missing = set(names) - set(d)
        if extra or missing:
            raise ValueError(f"{source}: feature keys {sorted(extra)} unknown, {sorted(missing)} missing")
        spec = cls(**{k: d[k] for k in names})
        if spec.n_frames < 2 or spec.window_samples < spec.frame_samples:
            raise ValueError(f"{source}: window_s={spec.window_s} holds fewer than 2 frames")
        return spec


def check_mono(audio: np.ndarray, *, what: str = "audio") -> np.ndarray:
    """A finite float64 1-D copy of ``audio``, or an AudioFormatError saying what is wrong."""
    a = np.asarray(audio)
    if a.ndim == 2 and 1 in a.shape:
        a = a.reshape(-1)
    if a.ndim != 1:
        raise AudioFormatError(
            f"{what} has shape {a.shape}; the identifier needs one channel [shape=(n_samples,)] (pick a channel)"
        )
    if not np.issubdtype(a.dtype, np.number):
        raise AudioFormatError(f"{what} has dtype {a.dtype}; expected numbers")
    a = a.astype(np.float64)
    bad = ~np.isfinite(a)
    if bad.any():
        raise AudioFormatError(f"{what} has {int(bad.sum())} non-finite samples (NaN or inf)")
    return a


def resample_to(x: np.ndarray, from_hz: float, to_hz: int) -> np.ndarray:
    """Polyphase resampling (scipy.signal.resample_poly, Kaiser window) from ``from_hz`` to ``to_hz``.

    The ratio is approximated by a fraction with denominator <= 1000 (exact for the usual
    8/16/22.05/32/44.1/96 kHz rates).
    """
    if math.isclose(from_hz, to_hz):
        return x
    frac = Fraction(to_hz / from_hz).limit_denominator(1000)
    return resample_poly(x, frac.numerator, frac.denominator)


def clip_features(x: np.ndarray, spec: FeatureSpec, *, plan: MfccPlan | None = None) -> np.ndarray:
    """Model inputs of a mono clip at ``spec.sample_rate_hz`` [shape=(n_windows, n_frames, n_features)].

    MFCC over the whole clip once, then windows of ``n_frames`` frames every
    ``step_frames`` frames: window w covers samples [w * step * hop, w * step * hop + window).
    A clip shorter than one window is an AudioFormatError. ``plan``: ``spec.mfcc_plan()``,
    passed in to save its set-up cost on repeated calls.
    """
    if x.shape[-1] < spec.window_samples:
        raise AudioFormatError(
            f"clip of {x.shape[-1] / spec.sample_rate_hz:.3f} s is shorter than the "
            f"{spec.window_s:g} s the identifier needs for one window"
        )
    c = (plan or spec.mfcc_plan())(x)
    if spec.drop_c0:
        c = c[1:]
    n_total = c.shape[1]
    n_windows = 1 + (n_total - spec.n_frames) // spec.step_frames
    starts = np.arange(n_windows) * spec.step_frames
    idx = starts[:, None] + np.arange(spec.n_frames)[None, :]
    return np.ascontiguousarray(c.T[idx], dtype=np.float32)
