"""The identifier end to end on real clips, ONNX against torch, and every bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from aim_mav.audio.recording import read_wav, write_wav
from aim_mav.errors import AimError, AimWarning, AudioFormatError
from aim_mav.identify import UNKNOWN, FeatureSpec, Identifier, ModelError, clip_features


# -- training on real clips -----------------------------------------------------------------


def test_training_on_real_clips_works_end_to_end(real_model) -> None:
    """Propeller vs motor clips: a tiny model classifies every held-out recording."""
    res, train, cal, test = real_model
    assert res.classes == ("crazyflie_propellers", "motor_throttle_clips")
    held = {c.group for c in test}
    assert held.isdisjoint({c.group for c in train} | {c.group for c in cal})
    assert {c.label for c in test} == set(res.classes)
    drone = [r for r in res.test_results if r.label != "_background"]
    assert len(drone) == 5
    for r in drone:
        assert r.name == r.label, r
        assert r.confidence > 0.5



def test_held_out_raw_wav_at_44k1_is_resampled_and_identified(real_model, shared_data) -> None:
    res, _, _, test = real_model
    clip = next(c for c in test if c.label == "crazyflie_propellers")
    fs, x = read_wav(shared_data / clip.group)
    assert fs == 44100
    with pytest.warns(AimWarning, match="44100 Hz resampled to the model's 48000 Hz"):
        r = res.identifier.identify(x[0], fs)
    assert r.name == "crazyflie_propellers"
    assert r.resampled_from_hz == 44100


def test_onnx_equals_torch_within_1e_4(trainer, real_model, rng) -> None:
    res = real_model[0]
    assert res.onnx_torch_max_diff <= 1e-4
    spec = res.identifier.spec
    tool = trainer
    real = clip_features(real_model[3][0].audio, spec)
    for X in (real, rng.standard_normal((1, spec.n_frames, spec.n_features)).astype(np.float32) * 20,
              rng.standard_normal((7, spec.n_frames, spec.n_features)).astype(np.float32) * 20):
        lo, eo = res.identifier.run_features(X)
        lt, et = tool.run_net(res.net, X)
        np.testing.assert_allclose(lo, lt, rtol=0, atol=1e-4)
        np.testing.assert_allclose(eo, et, rtol=0, atol=1e-4)


def test_training_is_reproducible_with_a_seed(trainer, real_model) -> None:
    from aim_mav.identify.dataset import windows_of

    _, train, _, _ = real_model
    spec = FeatureSpec()
    classes = tuple(sorted({c.label for c in train[::3]}))
    nets = []
    for _ in range(2):
        X, y, _ = windows_of(train[::3], spec, classes, rng=np.random.default_rng(3), copies=1)
        nets.append(trainer.train_net(X, y, len(classes), seed=3, epochs=2, hidden=8, log=lambda *_: None))
    a, b = (n.state_dict() for n in nets)
    assert all(np.array_equal(a[k].numpy(), b[k].numpy()) for k in a)
    X, y, _ = windows_of(train[::3], spec, classes, rng=np.random.default_rng(3), copies=1)
    other = trainer.train_net(X, y, len(classes), seed=4, epochs=2, hidden=8, log=lambda *_: None).state_dict()
    assert not all(np.array_equal(a[k].numpy(), other[k].numpy()) for k in a)


def test_sound_unlike_any_class_is_unknown(real_model, rng) -> None:
    """A pure 3 kHz tone is not forced into a class: its embedding lies far from both.
    (Broadband noise is not tested with this two-class model: the phone-recorded motor
    clips are themselves noise-like; the _background class handles that case.)"""
    ident = real_model[0].identifier
    fs = 48000
    tone = 0.1 * np.sin(2 * np.pi * 3000.0 * np.arange(2 * fs) / fs) + 1e-4 * rng.standard_normal(2 * fs)
    r = ident.identify(tone, fs)
    assert r.name == UNKNOWN, r
    assert r.distance > r.distance_threshold


def test_identify_windows_gives_one_answer_per_window(real_model) -> None:
    res, _, _, test = real_model
    clip = test[0]
    per = res.identifier.identify_windows(clip.audio, clip.sample_rate_hz)
    spec = res.identifier.spec
    n_frames_total = 1 + (clip.audio.size - spec.frame_samples) // spec.hop_samples
    assert len(per) == 1 + (n_frames_total - spec.n_frames) // spec.step_frames
    assert all(p.n_windows == 1 for p in per)


# -- bad input ------------------------------------------------------------------------------


def test_clip_shorter_than_the_model_needs(model_copy) -> None:
    ident = Identifier.load(model_copy)
    fs = ident.spec.sample_rate_hz
    with pytest.raises(AudioFormatError, match=r"clip of 0\.300 s is shorter than the 0\.5 s the identifier needs"):
        ident.identify(np.zeros(int(0.3 * fs)), fs)
    # just long enough works
    assert ident.identify(np.random.default_rng(0).standard_normal(ident.spec.window_samples), fs).n_windows == 1


def test_short_after_resampling(model_copy) -> None:
    ident = Identifier.load(model_copy)
    with pytest.warns(AimWarning, match="resampled"), pytest.raises(AudioFormatError, match="shorter than"):
        ident.identify(np.zeros(int(0.45 * 16000)), 16000)


def test_sample_rate_too_low_or_invalid(model_copy) -> None:
    ident = Identifier.load(model_copy)
    with pytest.raises(AudioFormatError, match="sample rate 4000 Hz is too low.*4000 Hz and need at least 8000 Hz"):
        ident.identify(np.zeros(4000 * 2), 4000)
    with pytest.raises(AudioFormatError, match="expected a positive number"):
        ident.identify(np.zeros(48000), -48000)


def test_wrong_sample_rate_is_resampled_and_said(model_copy, rng) -> None:
    ident = Identifier.load(model_copy)
    x48 = rng.standard_normal(48000)
    x96 = np.repeat(x48, 2)
    with pytest.warns(AimWarning, match="96000 Hz resampled to the model's 48000 Hz.*resample_poly"):
        r = ident.identify(x96, 96000)
    assert r.resampled_from_hz == 96000.0
    assert ident.identify(x48, 48000).resampled_from_hz is None


@pytest.mark.parametrize(
    "audio, match",
    [
        (np.zeros((2, 48000)), r"shape \(2, 48000\); the identifier needs one channel"),
        (np.array([np.nan] * 48000), "1 non-finite|48000 non-finite"),
        (np.array(["a"] * 10), "dtype"),
    ],
)
def test_bad_audio(model_copy, audio, match) -> None:
    ident = Identifier.load(model_copy)
    with pytest.raises(AudioFormatError, match=match):
        ident.identify(audio, 48000)


def test_missing_model_file(tmp_path) -> None:
    with pytest.raises(ModelError, match=r"nothere\.onnx: no such model file"):
        Identifier.load(tmp_path / "nothere.onnx")


def test_missing_metadata(model_copy) -> None:
    model_copy.with_suffix(".json").unlink()
    with pytest.raises(ModelError, match=r"model\.json: no such file \(the metadata that must sit beside model\.onnx\)"):
        Identifier.load(model_copy)


def test_corrupt_model_file(model_copy) -> None:
    blob = bytearray(model_copy.read_bytes())
    blob[len(blob) // 2 : len(blob) // 2 + 64] = b"\xff" * 64
    model_copy.write_bytes(bytes(blob))
    with pytest.raises(ModelError, match=r"model\.onnx: contents do not match the sha256 in model\.json"):
        Identifier.load(model_copy)


def test_garbage_model_file_with_matching_checksum(model_copy) -> None:
    import hashlib

    model_copy.write_bytes(b"this is not an onnx model")
    meta_path = model_copy.with_suffix(".json")
    meta = json.loads(meta_path.read_text())
    meta["onnx_sha256"] = hashlib.sha256(model_copy.read_bytes()).hexdigest()
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(ModelError, match=r"model\.onnx: not a loadable ONNX model"):
        Identifier.load(model_copy)


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda m: "{ not json", r"model\.json: not valid JSON \(line 1"),
        (lambda m: json.dumps({**m, "format": "other"}), "not identifier metadata"),
        (lambda m: json.dumps({**m, "format_version": 99}), "format_version 99"),
        (lambda m: json.dumps({k: v for k, v in m.items() if k != "calibration"}), "incomplete or malformed metadata"),
        (lambda m: json.dumps({**m, "classes": m["classes"][:1] * 2}), "expected >= 2 distinct names"),
        (lambda m: json.dumps({**m, "features": {**m["features"], "n_mfcc": 20}}), "does not take 19 features"),
    ],
)
def test_corrupt_metadata(model_copy, edit, match) -> None:
    meta_path = model_copy.with_suffix(".json")
    meta_path.write_text(edit(json.loads(meta_path.read_text())))
    with pytest.raises(ModelError, match=match):
        Identifier.load(model_copy)


def test_model_error_is_an_aim_error() -> None:
    assert issubclass(ModelError, AimError)


# -- CLI --------------------------------------------------------------------------------------


def test_cli_identify_json_and_text(model_copy, real_model, tmp_path, capsys) -> None:
    from aim_mav.cli import main

    clip = next(c for c in real_model[3] if c.label == "motor_throttle_clips")
    wav = tmp_path / "clip.wav"
    write_wav(wav, clip.sample_rate_hz, np.stack([np.zeros_like(clip.audio), clip.audio]))
    model = real_model[0].identifier.path
    assert main(["identify", str(wav), "--channel", "1", "--json", "--model", str(model)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["name"] == "motor_throttle_clips" and out["channel"] == 1 and 0.5 < out["confidence"] <= 1.0
    assert main(["identify", str(wav), "--channel", "1", "--model", str(model)]) == 0
    name, conf = capsys.readouterr().out.split()[:2]
    assert name == "motor_throttle_clips" and float(conf) == pytest.approx(out["confidence"], abs=1e-3)


def test_cli_bad_channel_and_missing_model(real_model, tmp_path, capsys) -> None:
    from aim_mav.cli import main

    wav = tmp_path / "mono.wav"
    write_wav(wav, 48000, np.zeros((1, 48000)))
    model = real_model[0].identifier.path
    assert main(["identify", str(wav), "--channel", "3", "--model", str(model)]) == 2
    assert "mono.wav has 1 channel(s); --channel 3 is not one of 0..0" in capsys.readouterr().err
    assert main(["identify", str(wav), "--model", str(tmp_path / "gone.onnx")]) == 2
    assert "ModelError" in capsys.readouterr().err
    short = tmp_path / "short.wav"
    write_wav(short, 48000, np.zeros((1, 4800)))
    assert main(["identify", str(short), "--model", str(model)]) == 2
    assert "short.wav: clip of 0.100 s is shorter than" in capsys.readouterr().err
