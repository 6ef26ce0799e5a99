"""A manifest is checked against its WAVs: rate, channels, length."""

from __future__ import annotations

import numpy as np
import pytest

from aim_mav.audio import open_recording, write_wav
from aim_mav.errors import AudioFormatError

MANIFEST = """\
sample_rate_hz: 48000
units: pascal
arrays:
  - id: a1
    geometry: respeaker_6mic
    position_m: [0.0, 0.0, 0.0]
    wav: a1.wav
    channels: [0, 1, 2, 3, 4, 5]
"""


def _write(tmp_path, audio, rate=48000, manifest=MANIFEST):
    write_wav(tmp_path / "a1.wav", rate, audio)
    (tmp_path / "manifest.yaml").write_text(manifest)
    return tmp_path / "manifest.yaml"


def test_reads_channels_first_in_geometry_order(tmp_path, rng) -> None:
    x = rng.normal(size=(8, 4800)).astype(np.float32)
    rec = open_recording(_write(tmp_path, x, manifest=MANIFEST.replace("[0, 1, 2, 3, 4, 5]", "[5, 4, 3, 2, 1, 0]")))
    got = rec.read_array("a1")
    assert got.shape == (6, 4800) and abs(rec.duration_s - 0.1) < 1e-12
    assert np.array_equal(got[0], x[5])


def test_too_few_channels(tmp_path, rng) -> None:
    with pytest.raises(AudioFormatError, match=r"a1.wav has 2 channels; respeaker_6mic .* needs 6"):
        open_recording(_write(tmp_path, rng.normal(size=(2, 480))))


def test_wrong_rate(tmp_path, rng) -> None:
    with pytest.raises(AudioFormatError, match=r"a1.wav: sample rate 44100 Hz; the manifest says 48000 Hz"):
        open_recording(_write(tmp_path, rng.normal(size=(6, 480)), rate=44100))


def test_missing_wav(tmp_path) -> None:
    (tmp_path / "manifest.yaml").write_text(MANIFEST)
    with pytest.raises(AudioFormatError, match=r"a1.wav: no such file"):
        open_recording(tmp_path / "manifest.yaml")


def test_arrays_of_different_length(tmp_path, rng) -> None:
    two = MANIFEST + "  - id: a2\n    geometry: respeaker_6mic\n    position_m: [3, 0, 0]\n    wav: a2.wav\n"
    write_wav(tmp_path / "a2.wav", 48000, rng.normal(size=(6, 9600)))
    with pytest.raises(AudioFormatError, match=r"arrays differ in length"):
        open_recording(_write(tmp_path, rng.normal(size=(6, 4800)), manifest=two))
