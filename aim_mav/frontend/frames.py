"""Frames: fixed windows over channels-first audio, stamped on the recording clock.

A frame is ``x[:, i*hop : i*hop + window]`` of audio ``[shape=(n_mics, n_samples)]``;
its time stamp is the window *centre*, ``t_s = t0_s + (i*hop + window/2) / fs``, the
time at which the array heard it (the tracker converts to emission time).
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from aim_mav.errors import AudioFormatError

__all__ = ["iter_frames", "frame_length"]


def frame_length(seconds: float, sample_rate_hz: float, *, what: str = "window_s") -> int:
    """Whole samples in ``seconds`` at ``sample_rate_hz`` (rounded), at least 16."""
    if not np.isfinite(seconds) or seconds <= 0:
        raise AudioFormatError(f"{what}={seconds!r} must be a positive number of seconds")
    n = int(round(seconds * sample_rate_hz))
    if n < 16:
        raise AudioFormatError(f"{what}={seconds:g} s is only {n} samples at {sample_rate_hz:g} Hz; at least 16 needed")
    return n


def iter_frames(
    audio: np.ndarray,
    sample_rate_hz: float,
    *,
    window_s: float = 0.05,
    hop_s: float = 0.05,
    t0_s: float = 0.0,
    allow_short: bool = False,
) -> Iterator[tuple[float, np.ndarray]]:
    """Yield ``(t_s, frame)`` with ``frame`` [shape=(n_mics, n_window)] (a view, not a copy).

    ``t_s`` is the centre of the window on the recording clock (``t0_s`` is the time of
    the first sample). Only whole windows are produced; a trailing partial window is
    dropped. Audio shorter than one window is an :class:`AudioFormatError` naming both
    lengths, unless ``allow_short``: then the whole (short) audio is yielded once, stamped
    at its own centre, and :class:`aim_mav.frontend.FrontEnd` flags it ``"short"``.
    A 1-D array is taken as one microphone.
    """
    if sample_rate_hz is None or not np.isfinite(sample_rate_hz) or sample_rate_hz <= 0:
        raise AudioFormatError(f"sample_rate_hz={sample_rate_hz!r} must be a positive number")
    x = np.asarray(audio)
    if x.ndim == 1:
        x = x[None, :]
    if x.ndim != 2:
        raise AudioFormatError(f"audio.shape={x.shape} must be (n_mics, n_samples)")
    n_win = frame_length(window_s, sample_rate_hz, what="window_s")
    n_hop = frame_length(hop_s, sample_rate_hz, what="hop_s")
    n = x.shape[1]
    if n < n_win:
        if allow_short and n > 0:
            yield t0_s + 0.5 * n / sample_rate_hz, x
            return
        raise AudioFormatError(
            f"audio has {n} samples ({n / sample_rate_hz * 1e3:.1f} ms); one window needs {n_win} "
            f"({window_s * 1e3:g} ms at {sample_rate_hz:g} Hz)"
        )
    half = 0.5 * n_win / sample_rate_hz
    for i, start in enumerate(range(0, n - n_win + 1, n_hop)):
        yield t0_s + start / sample_rate_hz + half, x[:, start : start + n_win]
