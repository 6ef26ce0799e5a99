"""Helpers for the live-capture tests: feeders, placements, seeded test signals."""

from __future__ import annotations

import os

import numpy as np

from aim_mav.audio.alsa_fake import FakeArray, FifoFeeder, to_int16_frames
from aim_mav.config import ArrayPlacement, load_geometry

RATE_HZ = 48000
BLOCK = 480  # PortAudio block = FIFO chunk (see alsa_fake: the file plugin reads one block per read)

DEVICES = (
    FakeArray("aimtest_seeed8mic", 8),     # ReSpeaker 6-mic HAT: 8 channels, mics 0-5
    FakeArray("aimtest_respeaker_usb", 6), # ReSpeaker USB v2.0, 6-ch firmware: mics 1-4
    FakeArray("aimtest2_seeed8mic", 8),    # a second 6-mic HAT on the same host
    FakeArray("aimtest_2ch", 2, exact_channels=True),  # a stereo device: too few channels
    FakeArray("aimtest_respeaker_fw1", 1, exact_channels=True),  # USB v2.0 on its 1-channel firmware
)


class Feed:
    """A feeder on one fake device's FIFO; drains stale frames first, stops at exit."""

    def __init__(self, fd: int, audio: np.ndarray, **kw) -> None:
        drain(fd)
        self.feeder = FifoFeeder(fd, to_int16_frames(audio), sample_rate_hz=RATE_HZ, chunk_frames=BLOCK, **kw)

    def __enter__(self) -> FifoFeeder:
        return self.feeder.start()

    def __exit__(self, *exc) -> None:
        self.feeder.stop()


def drain(fd: int) -> None:
    """Empty a FIFO (left-overs of an earlier test)."""
    os.set_blocking(fd, False)
    try:
        while True:
            try:
                if not os.read(fd, 1 << 20):
                    break
            except BlockingIOError:
                break
    finally:
        os.set_blocking(fd, True)


def placement(device: str, geometry: str = "respeaker_6mic", *, array_id: str = "a1", channels=None) -> ArrayPlacement:
    geom = load_geometry(geometry)
    return ArrayPlacement(id=array_id, geometry=geom, position_m=(0.0, 0.0, 0.0), device=device,
                          channels=tuple(channels) if channels is not None else geom.channels)


def make_signal(rng: np.random.Generator, n_channels: int, seconds: float) -> np.ndarray:
    """Seeded int16 noise, a different sequence per channel [shape=(n_channels, n)]."""
    return rng.integers(-20000, 20000, size=(n_channels, int(seconds * RATE_HZ)), dtype=np.int16)
