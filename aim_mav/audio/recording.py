"""Recordings on disk: a manifest plus one WAV per array, checked against each other.

:func:`open_recording` reads the manifest (:func:`aim_mav.config.load_manifest`) and checks
every WAV: it exists, its sample rate is the manifest's, it has the channels the manifest
names, and all arrays have the same length. Audio comes back channels first,
``[shape=(n_mics, n_samples)]``, as float64 (float32 on request) in pascal
(``units: pascal``) or full scale.
"""

from __future__ import annotations

import os
import wave
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.io import wavfile

from aim_mav.config import Manifest, ManifestArray, load_manifest
from aim_mav.errors import AudioFormatError

__all__ = ["Recording", "open_recording", "read_wav", "write_wav", "wav_info", "WavInfo"]


@dataclass(frozen=True)
class WavInfo:
    sample_rate_hz: int
    n_channels: int
    n_samples: int


def wav_info(path: Path) -> WavInfo:
    """Header of a WAV file, its samples memory-mapped, not read (24-bit WAVs, which
    cannot be mapped, are read whole)."""
    rate, x = _samples(path)
    n_ch = 1 if x.ndim == 1 else x.shape[1]
    return WavInfo(int(rate), int(n_ch), int(x.shape[0]))


def _samples(path: Path) -> tuple[int, np.ndarray]:
    """The samples as stored [shape=(n_samples, n_channels) or (n_samples,)], memory-mapped where scipy can."""
    try:
        try:
            return wavfile.read(path, mmap=True)
        except ValueError:  # (24-bit samples cannot be mapped: read them whole)
            return wavfile.read(path)
    except FileNotFoundError as err:
        raise AudioFormatError(f"{path}: no such file") from err
    except (ValueError, OSError, wave.Error) as err:
        raise AudioFormatError(f"{path}: not a readable WAV file ({err})") from err


def read_wav(
    path: str | os.PathLike[str],
    *,
    units: str = "full_scale",
    channels: Sequence[int] | None = None,
    n_samples: int | None = None,
    dtype: type[np.floating] = np.float64,
) -> tuple[int, np.ndarray]:
    """Read a WAV as float channels first [shape=(n_channels, n_samples)].

    Integer WAVs are scaled to full scale (+-1.0); float WAVs are taken as they are
    (pascal for ``units: pascal`` recordings). ``channels`` picks and orders channels,
    ``n_samples`` keeps the first samples only. The file is memory-mapped and copied out
    one channel at a time, so reading costs one ``dtype`` copy of what is kept (float32
    is exact for float32 and 16-bit WAVs, and is what the front end computes in).
    """
    path = Path(path)
    rate, x = _samples(path)
    if x.ndim == 1:
        x = x[:, None]
    integer = np.issubdtype(x.dtype, np.integer)
    if integer and units == "pascal":
        raise AudioFormatError(f"{path}: integer samples, but the manifest says units: pascal (expected a float WAV)")
    chans = range(x.shape[1]) if channels is None else channels
    n = x.shape[0] if n_samples is None else min(int(n_samples), x.shape[0])
    out = np.empty((len(chans), n), dtype)
    for row, c in zip(out, chans):
        col = x[:n, c]
        if x.dtype == np.uint8:
            np.subtract(col, 128.0, out=row)
            row /= 128.0
        elif integer:  # 1 / 2^(bits - 1): a power of two, so exactly x / 2^(bits - 1)
            np.multiply(col, 1.0 / -float(np.iinfo(x.dtype).min), out=row)
        else:
            row[...] = col
    return int(rate), out


def write_wav(path: str | os.PathLike[str], sample_rate_hz: int, audio: np.ndarray) -> None:
    """Write channels-first float audio [shape=(n_channels, n_samples)] as a float32 WAV."""
    audio = np.asarray(audio)
    if audio.ndim != 2:
        raise ValueError(f"audio.shape={audio.shape} must be (n_channels, n_samples)")
    wavfile.write(path, int(sample_rate_hz), np.ascontiguousarray(audio.T.astype(np.float32)))


@dataclass(frozen=True, eq=False)
class Recording:
    """A checked recording: the manifest and the length shared by all its WAVs."""

    manifest: Manifest
    n_samples: int

    @property
    def duration_s(self) -> float:
        return self.n_samples / self.manifest.sample_rate_hz

    def read_array(self, array_id: str, *, dtype: type[np.floating] = np.float64) -> np.ndarray:
        """The microphones of one array, in geometry order [shape=(n_mics, n_samples)]."""
        a = self.manifest.array(array_id)
        _, x = read_wav(a.wav_path, units=self.manifest.units, channels=a.placement.channels,
                        n_samples=self.n_samples, dtype=dtype)
        return x


def _check_array(manifest: Manifest, a: ManifestArray) -> WavInfo:
    info = wav_info(a.wav_path)
    name = a.wav_path.name
    if info.sample_rate_hz != manifest.sample_rate_hz:
        raise AudioFormatError(
            f"{name}: sample rate {info.sample_rate_hz} Hz; the manifest says {manifest.sample_rate_hz} Hz"
        )
    need = max(a.placement.channels) + 1
    if info.n_channels < need:
        geom = a.placement.geometry
        raise AudioFormatError(
            f"{name} has {info.n_channels} channel{'s' if info.n_channels != 1 else ''}; "
            f"{geom.name} on channels {list(a.placement.channels)} needs {need} (or a channel map)"
        )
    return info


def open_recording(path: str | os.PathLike[str], *, min_duration_s: float = 0.0) -> Recording:
    """Load a manifest and check its WAVs; all arrays must be equally long (within 1 ms)."""
    manifest = load_manifest(path)
    infos = {a.id: _check_array(manifest, a) for a in manifest.arrays}
    lengths = {k: v.n_samples for k, v in infos.items()}
    n = min(lengths.values())
    if max(lengths.values()) - n > manifest.sample_rate_hz // 1000:
        detail = ", ".join(f"{k}: {v / manifest.sample_rate_hz:.3f} s" for k, v in lengths.items())
        raise AudioFormatError(f"{manifest.path}: arrays differ in length ({detail})")
    if n / manifest.sample_rate_hz < min_duration_s:
        raise AudioFormatError(f"{manifest.path}: {n / manifest.sample_rate_hz:.3f} s of audio; at least {min_duration_s:g} s needed")
    return Recording(manifest, n)
