"""FrontEnd: observations on clean audio, and defined behaviour on bad input (one test each)."""

import subprocess
import sys

import numpy as np
import pytest

import frontend_synth as synth
from aim_mav.config import load_drone, load_geometry
from aim_mav.errors import AudioFormatError
from aim_mav.frontend import FrontEnd, iter_frames

FS = 48000
C = 343.0


@pytest.fixture(scope="module")
def scene():
    rng = np.random.default_rng(11)
    g = load_geometry("respeaker_6mic")
    x = synth.render(rng, g.mics_m, synth.direction(-60.0, 35.0) * 4.0, fs=FS, duration_s=0.5, c=C,
                     rotors=(synth.Rotor(330.0),) * 4)
    return g, x


def _front(g, units="pascal"):
    return FrontEnd(g, sample_rate_hz=FS, speed_of_sound_m_s=C, drone=load_drone("dji_mini2"), units=units)


def _first_good(fe, x):
    obs = [fe.process(t, fr) for t, fr in iter_frames(x, FS)]
    return obs


def test_clean_observation(scene):
    g, x = scene
    obs = _first_good(_front(g), x)
    o = obs[-1]
    assert o.flags == frozenset()
    assert synth.angle_error_deg(o.doa.azimuth_rad, -60.0) < 1.0
    assert abs(np.degrees(o.doa.elevation_rad) - 35.0) < 1.5
    assert abs(o.bpf.bpf_hz - 330.0) < 2.0
    # 77 dB at 1 m, 4 m away: ~65 dB SPL of drone plus 50 dB ambient
    assert 60.0 < o.level_db < 70.0
    # tonal vs in-band (<= 8 kHz) rotor broadband: -4 dB of the tonal power over the whole
    # band, 74 % of it below 8 kHz -> about +5 dB (its spectrum is not flat: +-2 dB); the
    # estimator itself reads tones in white noise within 1 dB (test below)
    assert 3.0 < o.snr_db < 9.0
    assert o.t_s == pytest.approx(0.475)


@pytest.mark.parametrize("snr", [0.0, 10.0, 20.0])
def test_snr_of_harmonics_in_white_noise(rng, snr):
    from aim_mav.frontend import BpfAnalyzer
    from aim_mav.frontend.level import snr_db

    t = np.arange(FS) / FS
    x = sum(10 ** (-3 * k / 20) * np.sin(2 * np.pi * 330 * k * t + k) for k in range(1, 9))
    band = (8.5 * 520 - 0.45 * 200) / (FS / 2)  # the SNR band: 0.45 x search floor .. (K + 0.5) x search top
    x = x + rng.standard_normal(FS) * np.sqrt(np.mean(x**2) / 10 ** (snr / 10) / band)
    an = BpfAnalyzer(FS, search_hz=(200, 520))
    v = []
    for i in range(0, FS - 4800, 2400):
        e = an.update(x[i : i + 2400])
        v.append(snr_db(an.last_peaks, e, an.last_band))
    assert abs(np.median(v) - snr) < 1.5


def test_nan_and_inf_samples_are_flagged_and_zeroed(scene):
    g, x = scene
    fr = x[:, 2400:4800].copy()
    fr[1, 100:140] = np.nan
    fr[4, 7] = np.inf
    o = _front(g).process(0.1, fr)
    assert "nan" in o.flags
    assert o.doa is not None and np.isfinite(o.doa.azimuth_rad)
    assert np.isfinite(o.level_db)


def test_all_nan_channel_is_a_dead_mic(scene):
    g, x = scene
    fr = x[:, 2400:4800].copy()
    fr[3] = np.nan
    o = _front(g).process(0.1, fr)
    assert {"nan", "dead_mic"} <= o.flags
    assert synth.angle_error_deg(o.doa.azimuth_rad, -60.0) < 3.0


def test_silence_gives_no_direction_and_no_bpf(scene):
    g, _ = scene
    o = _front(g).process(0.1, np.zeros((6, 2400)))
    assert "silent" in o.flags and o.doa is None and o.bpf is None
    assert np.isnan(o.snr_db)


def test_clipping_is_flagged_and_lowers_quality(scene):
    g, x = scene
    fr = x[:, 2400:4800] / np.max(np.abs(x)) * 4.0
    clean = _front(g, "full_scale").process(0.1, fr)
    clipped = _front(g, "full_scale").process(0.1, np.clip(fr, -1.0, 1.0))
    assert "clipped" in clipped.flags and "clipped" not in clean.flags
    assert clipped.doa.quality < clean.doa.quality


def test_dc_offset_is_flagged_and_removed(scene):
    g, x = scene
    fr = x[:, 2400:4800]
    o_dc = _front(g).process(0.1, fr + 5.0)
    o = _front(g).process(0.1, fr)
    assert "dc_offset" in o_dc.flags
    assert o_dc.doa.azimuth_rad == pytest.approx(o.doa.azimuth_rad, abs=1e-6)


def test_a_float32_frame_gives_the_observation_of_its_float64_twin(scene):
    """``observe`` reads recordings as float32: the tracks must not depend on it."""
    g, x = scene
    x32 = (x + 0.3).astype(np.float32)                       # (with a DC offset to remove)
    o32 = _first_good(_front(g), x32)
    o64 = _first_good(_front(g), x32.astype(np.float64))
    assert o32 == o64


def test_dead_microphone_is_flagged_and_left_out(scene):
    g, x = scene
    fr = x[:, 2400:4800].copy()
    fr[5] = 1e-9 * np.random.default_rng(0).standard_normal(2400)
    o = _front(g).process(0.1, fr)
    assert "dead_mic" in o.flags
    assert synth.angle_error_deg(o.doa.azimuth_rad, -60.0) < 3.0


def test_short_frame_is_padded_and_flagged(scene):
    g, x = scene
    o = _front(g).process(0.01, x[:, :1000])
    assert "short" in o.flags


def test_wrong_channel_count_is_a_clear_error(scene):
    g, x = scene
    with pytest.raises(AudioFormatError, match=r"respeaker_6mic needs \(6, n_samples\)"):
        _front(g).process(0.1, x[:4, :2400])


def test_bad_units_are_a_clear_error(scene):
    g, _ = scene
    with pytest.raises(AudioFormatError, match="units='volts'"):
        FrontEnd(g, sample_rate_hz=FS, speed_of_sound_m_s=C, units="volts")


def test_cli_bpf_on_a_wav_shorter_than_one_window(tmp_path):
    from aim_mav.audio import write_wav

    p = tmp_path / "short.wav"
    write_wav(p, FS, np.zeros((1, 1000)))
    r = subprocess.run([sys.executable, "-m", "aim_mav.cli", "bpf", str(p), "-o", str(tmp_path / "b.csv")],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert "AudioFormatError" in r.stderr and "one window needs 2400" in r.stderr


def test_cli_bpf_writes_the_column_contract(tmp_path, rng):
    from aim_mav.audio import write_wav

    x = synth.render(rng, np.zeros((1, 3)), np.array([1.0, 0, 0]), fs=FS, duration_s=0.3,
                     rotors=(synth.Rotor(330.0),) * 4, ambient_db=None, self_noise_db=None)
    p = tmp_path / "a.wav"
    write_wav(p, FS, np.vstack([x, x]) * 10)
    out = tmp_path / "b.csv"
    r = subprocess.run([sys.executable, "-m", "aim_mav.cli", "bpf", str(p), "--channel", "1", "--drone", "dji_mini2",
                        "-o", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lines = out.read_text().splitlines()
    assert lines[0] == "t_s,bpf_hz,n_peaks,peaks_hz"
    t, bpf, n, peaks = lines[-1].split(",")
    assert abs(float(bpf) - 330.0) < 2.0 and n == "1" and abs(float(peaks) - float(bpf)) < 1e-3
    r = subprocess.run([sys.executable, "-m", "aim_mav.cli", "bpf", str(p), "--channel", "5", "-o", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "--channel 5" in r.stderr


def test_cli_doa_writes_the_column_contract(tmp_path, scene):
    from aim_mav.audio import write_wav

    g, x = scene
    write_wav(tmp_path / "a1.wav", FS, x)
    (tmp_path / "rec.yaml").write_text(
        "sample_rate_hz: 48000\nspeed_of_sound_m_s: 343.0\nunits: pascal\narrays:\n"
        "  - id: a1\n    geometry: respeaker_6mic\n    position_m: [0, 0, 0]\n    yaw_deg: 0\n"
        "    wav: a1.wav\n    channels: [0, 1, 2, 3, 4, 5]\n"
    )
    out = tmp_path / "doa.csv"
    r = subprocess.run([sys.executable, "-m", "aim_mav.cli", "doa", str(tmp_path / "rec.yaml"), "-o", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lines = out.read_text().splitlines()
    assert lines[0] == "t_s,array_id,azimuth_deg,elevation_deg,quality"
    assert len(lines) == 1 + 10
    t, aid, az, el, q = lines[-1].split(",")
    assert aid == "a1" and abs(float(az) + 60.0) < 1.0 and abs(float(el) - 35.0) < 1.5 and 0 < float(q) <= 1


def test_observe_gives_one_observation_per_array_and_window(tmp_path, scene):
    from aim_mav.audio import open_recording, write_wav
    from aim_mav.errors import ConfigError
    from aim_mav.frontend import observe

    g, x = scene
    write_wav(tmp_path / "a1.wav", FS, x)
    write_wav(tmp_path / "a2.wav", FS, x[::-1].copy())  # mics in reverse order: another direction
    arrays = "".join(
        f"  - id: {aid}\n    geometry: respeaker_6mic\n    position_m: [0, 0, 0]\n    yaw_deg: 0\n"
        f"    wav: {aid}.wav\n    channels: [0, 1, 2, 3, 4, 5]\n" for aid in ("a1", "a2")
    )
    (tmp_path / "rec.yaml").write_text("sample_rate_hz: 48000\nspeed_of_sound_m_s: 343.0\nunits: pascal\n"
                                       "drone: dji_mini2\narrays:\n" + arrays)
    rec = open_recording(tmp_path / "rec.yaml")
    out = list(observe(rec))
    assert len(out) == 10
    t, obs = out[-1]
    assert t == pytest.approx(0.475) and [o.array_id for o in obs] == ["a1", "a2"]
    assert synth.angle_error_deg(obs[0].doa.azimuth_rad, -60.0) < 1.0
    assert synth.angle_error_deg(obs[1].doa.azimuth_rad, -60.0) > 10.0
    assert all(abs(o.bpf.bpf_hz - 330.0) < 2.0 for o in obs)
    (t, only), = list(observe(rec, window_s=0.5, hop_s=0.5, array_ids=["a2"]))
    assert len(only) == 1 and only[0].array_id == "a2"
    with pytest.raises(ConfigError, match="no array 'zz'"):
        list(observe(rec, array_ids=["zz"]))
