"""A manifest is checked against its WAVs: rate, channels, length."""

from __future__ import annotations

import wave

import numpy as np
import pytest

from aim_mav.audio import open_recording, read_wav, write_wav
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


def test_float32_reads_are_the_stored_samples_and_float64_the_same_values(tmp_path, rng) -> None:
    x = rng.normal(size=(6, 4800)).astype(np.float32)
    rec = open_recording(_write(tmp_path, x))
    got32, got64 = rec.read_array("a1", dtype=np.float32), rec.read_array("a1")
    assert got32.dtype == np.float32 and got32.flags.c_contiguous and np.array_equal(got32, x)
    assert got64.dtype == np.float64 and np.array_equal(got64, x.astype(np.float64))


@pytest.mark.parametrize("width, dtype", [(1, np.uint8), (2, np.int16), (3, None), (4, np.int32)])
def test_integer_wavs_are_full_scale_in_either_precision(tmp_path, width, dtype) -> None:
    """8, 16, 24 and 32-bit PCM (24-bit cannot be memory-mapped: it is read whole)."""
    bits = 8 * width
    codes = np.array([[-(2 ** (bits - 1)), -1, 0, 1, 2 ** (bits - 1) - 1]] * 2).T  # [shape=(n, 2)]
    path = tmp_path / "pcm.wav"
    if width == 1:
        raw = (codes + 128).astype(np.uint8).tobytes()
    elif width == 3:
        raw = b"".join(int(v).to_bytes(3, "little", signed=True) for v in codes.ravel())
    else:
        raw = codes.astype(dtype).tobytes()
    with wave.open(str(path), "wb") as w:
        w.setnchannels(2)
        w.setsampwidth(width)
        w.setframerate(48000)
        w.writeframes(raw)
    want = codes.T / 2.0 ** (bits - 1)
    for prec in (np.float64, np.float32):
        rate, got = read_wav(path, dtype=prec, channels=[1], n_samples=4)
        assert rate == 48000 and got.dtype == prec and got.shape == (1, 4)
        assert np.allclose(got, want[1:, :4], rtol=0, atol=2.0**-23), (bits, prec)
    assert np.array_equal(read_wav(path)[1], want)  # float64: exact


def test_integer_wav_with_pascal_units_is_refused(tmp_path) -> None:
    path = tmp_path / "pcm.wav"
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(48000)
        w.writeframes(np.zeros(480, np.int16).tobytes())
    with pytest.raises(AudioFormatError, match="integer samples, but the manifest says units: pascal"):
        read_wav(path, units="pascal")
