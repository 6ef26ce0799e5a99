"""MFCC over the drone band: checked against librosa (an independent implementation)."""

from __future__ import annotations

import numpy as np
import pytest

from aim_mav.frontend.mfcc import hz_to_mel, mel_filterbank, mel_to_hz, mfcc

librosa = pytest.importorskip("librosa")

FS = 48000


def _librosa_mfcc(x: np.ndarray, fs: int, **kw) -> np.ndarray:
    """librosa with the parameters our function documents (center=False, periodic Hann,
    n_fft = win, Slaney mel, power 2, 10 log10 with amin, orthonormal DCT-II)."""
    win = int(round(kw["frame_s"] * fs))
    hop = int(round(kw["hop_s"] * fs))
    S = librosa.feature.melspectrogram(
        y=x, sr=fs, n_fft=win, hop_length=hop, win_length=win, window="hann", center=False,
        power=2.0, n_mels=kw["n_mels"], fmin=kw["fmin_hz"], fmax=kw["fmax_hz"], htk=False, norm="slaney",
    )
    db = librosa.power_to_db(S, ref=1.0, amin=1e-10, top_db=kw.get("top_db"))
    return librosa.feature.mfcc(S=db, n_mfcc=kw["n_mfcc"], dct_type=2, norm="ortho", lifter=0)


def _drone_like(rng: np.random.Generator, fs: int, n: int, bpf_hz: float) -> np.ndarray:
    t = np.arange(n) / fs
    x = sum(10 ** (-3 * k / 20) * np.sin(2 * np.pi * k * bpf_hz * t + rng.uniform(0, 2 * np.pi)) for k in range(1, 9))
    return 0.1 * x + 0.01 * rng.standard_normal(n)


@pytest.mark.parametrize(
    "params",
    [
        dict(n_mfcc=32, n_mels=64, fmin_hz=50.0, fmax_hz=4000.0, frame_s=0.05, hop_s=0.025),
        dict(n_mfcc=13, n_mels=40, fmin_hz=100.0, fmax_hz=8000.0, frame_s=0.032, hop_s=0.010, top_db=80.0),
    ],
)
def test_mfcc_matches_librosa(rng: np.random.Generator, params: dict) -> None:
    x = _drone_like(rng, FS, FS, 328.0)
    ours = mfcc(x, FS, **params)
    ref = _librosa_mfcc(x, FS, **params)
    assert ours.shape == ref.shape
    # Tolerance: both are float64 pipelines of the same formula; 1e-6 dB-scale units
    # (coefficients are ~1e1-1e3) leaves room only for summation order.
    np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-6 * np.abs(ref).max())


def test_mfcc_matches_librosa_on_real_propeller(shared_data) -> None:
    from aim_mav.audio.recording import read_wav

    fs, x = read_wav(shared_data / "crazyflie_propellers" / "50000.wav")
    p = dict(n_mfcc=32, n_mels=64, fmin_hz=50.0, fmax_hz=4000.0, frame_s=0.05, hop_s=0.025)
    ours = mfcc(x[0], fs, **p)
    ref = _librosa_mfcc(x[0].astype(np.float64), fs, **p)
    np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-6 * np.abs(ref).max())


def test_mel_filterbank_matches_librosa() -> None:
    ours = mel_filterbank(FS, 2400, n_mels=64, fmin_hz=50.0, fmax_hz=4000.0)
    ref = librosa.filters.mel(sr=FS, n_fft=2400, n_mels=64, fmin=50.0, fmax=4000.0, htk=False, norm="slaney")
    np.testing.assert_allclose(ours, ref, rtol=1e-5, atol=1e-9)


def test_mel_scale_round_trip_and_break_point() -> None:
    f = np.array([0.0, 50.0, 999.0, 1000.0, 1001.0, 4000.0, 12000.0])
    np.testing.assert_allclose(mel_to_hz(hz_to_mel(f)), f, rtol=1e-12, atol=1e-9)
    assert hz_to_mel(1000.0) == pytest.approx(15.0)
    assert hz_to_mel(6400.0) == pytest.approx(15.0 + 27.0)  # 27 mels per factor 6.4


def test_frame_count_and_short_input() -> None:
    x = np.zeros(FS)
    c = mfcc(x, FS, frame_s=0.05, hop_s=0.025)
    assert c.shape == (32, 1 + (FS - 2400) // 1200)
    assert mfcc(np.zeros(100), FS).shape == (32, 0)
    # silence sits on the floor: c0 = sqrt(n_mels) * 10 log10(amin), the rest zero
    np.testing.assert_allclose(c[0], np.sqrt(64) * -100.0)
    np.testing.assert_allclose(c[1:], 0.0, atol=1e-9)


def test_gain_moves_only_c0(rng: np.random.Generator) -> None:
    x = _drone_like(rng, FS, FS // 2, 600.0)
    a, b = mfcc(x, FS), mfcc(10.0 * x, FS)   # +20 dB
    np.testing.assert_allclose(b[0] - a[0], np.sqrt(64) * 20.0, atol=1e-6)
    np.testing.assert_allclose(b[1:], a[1:], atol=1e-6)


def test_bpf_moves_the_spectrum_envelope(rng: np.random.Generator) -> None:
    """A 2x higher BPF must change the cepstrum far more than a fresh noise draw does."""
    a = mfcc(_drone_like(rng, FS, FS, 300.0), FS).mean(axis=1)
    a2 = mfcc(_drone_like(rng, FS, FS, 300.0), FS).mean(axis=1)
    b = mfcc(_drone_like(rng, FS, FS, 600.0), FS).mean(axis=1)
    assert np.linalg.norm(b[1:] - a[1:]) > 10 * np.linalg.norm(a2[1:] - a[1:])


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(fmax_hz=30000.0), "Nyquist"),
        (dict(fmin_hz=5000.0, fmax_hz=4000.0), "fmin_hz"),
        (dict(n_mfcc=80), "n_mfcc"),
        (dict(frame_s=0.0), "frame_s"),
    ],
)
def test_bad_parameters(kw: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        mfcc(np.zeros(FS), FS, **kw)


def test_bad_shape() -> None:
    with pytest.raises(ValueError, match="mono"):
        mfcc(np.zeros((2, FS)), FS)


def test_float32_plan_agrees_with_float64(rng: np.random.Generator) -> None:
    from aim_mav.frontend.mfcc import MfccPlan

    x = _drone_like(rng, FS, FS, 450.0)
    a = MfccPlan.create(FS)(x)
    b = MfccPlan.create(FS, dtype=np.float32)(x)
    # float32 carries ~7 digits; 1e-4 of the coefficients' scale bounds the rounding
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-4 * np.abs(a).max())
    assert np.abs(b - a).max() > 0   # it really ran in float32
    with pytest.raises(ValueError, match="float64 or numpy.float32"):
        MfccPlan.create(FS, dtype=np.int16)
